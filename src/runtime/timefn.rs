//! Scalar and vector functions of time for loads and drivers.

use super::kinematics::V3;

/// A scalar function of time.
#[derive(Clone, Debug, PartialEq)]
pub enum TimeFn {
    /// `c`.
    Constant(f64),
    /// Piecewise linear through `(t, value)` points (increasing t), constant
    /// beyond the ends.
    Table(Vec<(f64, f64)>),
    /// `offset + amplitude · sin(2π frequency t + phase)`.
    Sine {
        /// Amplitude.
        amplitude: f64,
        /// Frequency \[Hz\].
        frequency: f64,
        /// Phase \[rad\].
        phase: f64,
        /// Offset.
        offset: f64,
    },
    /// `Σ c_k t^k`.
    Polynomial(Vec<f64>),
    /// `v0` before `t0`, `v1` after `t1`, a quintic (C²) blend between.
    SmoothStep {
        /// Start time.
        t0: f64,
        /// End time.
        t1: f64,
        /// Value before t0.
        v0: f64,
        /// Value after t1.
        v1: f64,
    },
    /// The angle of a spin-up to the rate `omega` over `duration` T (Kane,
    /// Ryan & Banerjee 1987): the rate `Ω(t) = (Ω_s/T)(t − (T/2π)
    /// sin(2πt/T))` for `0 ≤ t < T`, then `Ω_s`; the angle
    /// `φ(t) = ∫₀ᵗ Ω = (Ω_s/T)(t²/2 + (T/2π)² (cos(2πt/T) − 1))` for
    /// `0 ≤ t < T`, `Ω_s (t − T/2)` after, 0 before. Ω and Ω̇ are
    /// continuous (Ω̇ = (Ω_s/T)(1 − cos 2πt/T)).
    SpinUp {
        /// Final rate Ω_s \[rad/s\].
        omega: f64,
        /// Spin-up time T \[s\].
        duration: f64,
    },
}

impl TimeFn {
    /// Value at `t`.
    pub fn value(&self, t: f64) -> f64 {
        match self {
            TimeFn::Constant(c) => *c,
            TimeFn::Table(pts) => interpolate(
                pts,
                t,
                |p| p.0,
                |a, b, s| a.1 + s * (b.1 - a.1),
                |p| p.1,
                Default::default(),
            ),
            TimeFn::Sine {
                amplitude,
                frequency,
                phase,
                offset,
            } => offset + amplitude * (2.0 * std::f64::consts::PI * frequency * t + phase).sin(),
            TimeFn::Polynomial(c) => c.iter().rev().fold(0.0, |acc, ck| acc * t + ck),
            TimeFn::SmoothStep { t0, t1, v0, v1 } => {
                if t <= *t0 {
                    *v0
                } else if t >= *t1 {
                    *v1
                } else {
                    let s = (t - t0) / (t1 - t0);
                    v0 + (v1 - v0) * s * s * s * (10.0 + s * (-15.0 + 6.0 * s))
                }
            }
            TimeFn::SpinUp { omega, duration } => {
                let (w, tt) = (*omega, *duration);
                if t <= 0.0 {
                    0.0
                } else if t < tt {
                    let c = tt / (2.0 * std::f64::consts::PI);
                    w / tt * (0.5 * t * t + c * c * ((t / c).cos() - 1.0))
                } else {
                    w * (t - 0.5 * tt)
                }
            }
        }
    }

    /// Checks the parameters; `Err` says what is wrong.
    pub fn validate(&self) -> Result<(), String> {
        match self {
            TimeFn::Table(pts) => check_table(pts.iter().map(|p| p.0)),
            TimeFn::SmoothStep { t0, t1, .. } if !(t1 > t0) => {
                Err(format!("t1 = {t1} must be greater than t0 = {t0}"))
            }
            TimeFn::Polynomial(c) if c.is_empty() => {
                Err("polynomial needs at least one coefficient".into())
            }
            TimeFn::SpinUp { omega, duration }
                if !(*duration > 0.0 && duration.is_finite() && omega.is_finite()) =>
            {
                Err(format!("spin_up needs a finite omega and a positive duration, got omega = {omega}, duration = {duration}"))
            }
            _ => Ok(()),
        }
    }
}

fn check_table(mut ts: impl Iterator<Item = f64>) -> Result<(), String> {
    let Some(mut prev) = ts.next() else {
        return Err("the table is empty".into());
    };
    for t in ts {
        if !(t > prev) {
            return Err(format!(
                "table times must increase strictly ({t} follows {prev})"
            ));
        }
        prev = t;
    }
    Ok(())
}

fn interpolate<P, R>(
    pts: &[P],
    t: f64,
    time: impl Fn(&P) -> f64,
    lerp: impl Fn(&P, &P, f64) -> R,
    val: impl Fn(&P) -> R,
    empty: R,
) -> R {
    let n = pts.len();
    if n == 0 {
        return empty;
    }
    if t <= time(&pts[0]) {
        return val(&pts[0]);
    }
    if t >= time(&pts[n - 1]) {
        return val(&pts[n - 1]);
    }
    let k = pts.partition_point(|p| time(p) <= t);
    let (a, b) = (&pts[k - 1], &pts[k]);
    lerp(a, b, (t - time(a)) / (time(b) - time(a)))
}

/// A vector function of time (point forces and torques).
#[derive(Clone, Debug, PartialEq)]
pub enum VecFn {
    /// `v · f(t)`.
    Scaled(V3, TimeFn),
    /// Piecewise linear through `(t, v)` points, constant beyond the ends.
    Table(Vec<(f64, V3)>),
}

impl VecFn {
    /// Value at `t`.
    pub fn value(&self, t: f64) -> V3 {
        match self {
            VecFn::Scaled(v, f) => v * f.value(t),
            VecFn::Table(pts) => interpolate(
                pts,
                t,
                |p| p.0,
                |a, b, s| a.1 + s * (b.1 - a.1),
                |p| p.1,
                Default::default(),
            ),
        }
    }

    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), String> {
        match self {
            VecFn::Scaled(_, f) => f.validate(),
            VecFn::Table(pts) => check_table(pts.iter().map(|p| p.0)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values() {
        let t = TimeFn::Table(vec![(0.0, 0.0), (1.0, 2.0), (3.0, 2.0)]);
        assert_eq!(t.value(-1.0), 0.0);
        assert_eq!(t.value(0.5), 1.0);
        assert_eq!(t.value(2.0), 2.0);
        assert_eq!(t.value(5.0), 2.0);
        assert_eq!(TimeFn::Polynomial(vec![1.0, 2.0, 3.0]).value(2.0), 17.0);
        let s = TimeFn::SmoothStep {
            t0: 1.0,
            t1: 2.0,
            v0: 0.0,
            v1: 1.0,
        };
        assert_eq!(s.value(1.5), 0.5);
        assert!(TimeFn::Table(vec![(0.0, 0.0), (0.0, 1.0)])
            .validate()
            .is_err());
        let v = VecFn::Table(vec![
            (0.0, V3::new(0.0, 0.0, 0.0)),
            (2.0, V3::new(2.0, 4.0, 0.0)),
        ]);
        assert_eq!(v.value(1.0), V3::new(1.0, 2.0, 0.0));
    }

    /// The spin-up angle's derivatives (central differences) are the rate
    /// Ω(t) of Kane, Ryan & Banerjee and its derivative, continuous at T.
    #[test]
    fn spin_up_rate() {
        let (w, tt) = (6.0, 15.0);
        let f = TimeFn::SpinUp {
            omega: w,
            duration: tt,
        };
        let pi2 = 2.0 * std::f64::consts::PI;
        let rate = |t: f64| {
            if t < tt {
                w / tt * (t - tt / pi2 * (pi2 * t / tt).sin())
            } else {
                w
            }
        };
        let h = 1e-4;
        for t in [0.5, 3.0, 7.5, 14.9, 15.0, 15.1, 30.0] {
            let d = (f.value(t + h) - f.value(t - h)) / (2.0 * h);
            assert!((d - rate(t)).abs() < 1e-7, "t = {t}: {d} vs {}", rate(t));
            let dd = (f.value(t + h) - 2.0 * f.value(t) + f.value(t - h)) / (h * h);
            let acc = if t < tt {
                w / tt * (1.0 - (pi2 * t / tt).cos())
            } else {
                0.0
            };
            assert!((dd - acc).abs() < 1e-4, "t = {t}: {dd} vs {acc}");
        }
        assert_eq!(f.value(-1.0), 0.0);
        assert!((f.value(tt) - 0.5 * w * tt).abs() < 1e-12);
        assert!(TimeFn::SpinUp {
            omega: 1.0,
            duration: 0.0
        }
        .validate()
        .is_err());
    }
}
