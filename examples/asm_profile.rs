use ffr_reduce::{fem, mesh::Mesh};
use std::time::Instant;
fn main() {
    let path = std::env::args().nth(1).unwrap();
    let mesh = Mesh::read(&path).unwrap();
    let t = Instant::now();
    let p = fem::pattern::NodePattern::of_mesh(&mesh);
    eprintln!("pattern {:.3}", t.elapsed().as_secs_f64());
    let t = Instant::now();
    let c = fem::pattern::colour_elements(&mesh, 64);
    eprintln!("colour {:.3} ({} colours)", t.elapsed().as_secs_f64(), c.len());
    let t = Instant::now();
    let _s = p.vector_symbolic();
    eprintln!("vector symbolic {:.3}", t.elapsed().as_secs_f64());
    let t = Instant::now();
    let a = fem::assemble(&mesh, &fem::MaterialAssignment::default()).unwrap();
    eprintln!("assemble {:.3}", t.elapsed().as_secs_f64());
    let t = Instant::now();
    let _m = a.mass();
    eprintln!("mass {:.3}", t.elapsed().as_secs_f64());
}
