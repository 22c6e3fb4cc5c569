//! Allocator settings of the process.

/// Makes freed large blocks stay with the allocator, for the next phase to
/// reuse, instead of going back to the system and returning as fresh pages.
///
/// glibc serves blocks above its mmap threshold (at most 32 MB) by `mmap`
/// and unmaps them when they are freed, so the next large block is faulted
/// in and zeroed by the kernel again, page by page. The pipeline allocates
/// and frees hundreds of megabytes per phase (assembly, the pattern of
/// `K − σM`, factors, the Lanczos basis, residual blocks). With `mmap` off
/// (`M_MMAP_MAX = 0`) and the top of the heap returned only beyond 1 GiB
/// (`M_TRIM_THRESHOLD`), freed blocks are reused: on the 122 760-DOF
/// benchmark beam (`ffr-reduce modes --no-sturm`, three alternating pairs)
/// page faults went from 5.2·10⁵ to 4.6·10⁵, system time from 1.49 to
/// 1.34 s and wall time from 5.49 to 5.39 s; peak memory from 2.07 to
/// 2.16 GiB (with the Sturm check).
///
/// That alone does not cover the worker threads. glibc gives each thread an
/// arena of 64 MiB heaps made by `mmap`; a block too large for a heap gets
/// one of its own (`M_MMAP_MAX` does not stop that), and a heap that becomes
/// empty is unmapped. The update matrices of the Sturm count and the
/// factorisation's work blocks came and went this way: 5.6 GB was unmapped
/// during one `modes` run on the benchmark beam, and faulted in and zeroed
/// again. One arena for all threads (`M_ARENA_MAX = 1`, the main heap, kept
/// as above) removes this: four alternating rounds of `modes` gave page
/// faults 4.7–5.1·10⁵ → 4.1–4.2·10⁵, system time 0.89–1.06 → 0.72–0.94 s,
/// peak memory 1.61–1.69 → 1.55–1.59 GB, wall time the same within the
/// noise (6.49–6.77 against 6.43–6.96 s). The threads allocate per task,
/// not in inner loops, so sharing the arena's lock costs nothing measured.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
pub fn keep_freed_memory() {
    extern "C" {
        fn mallopt(param: i32, value: i32) -> i32;
    }
    // From glibc's <malloc.h>.
    const M_TRIM_THRESHOLD: i32 = -1;
    const M_MMAP_MAX: i32 = -4;
    const M_ARENA_MAX: i32 = -8;
    // SAFETY: `mallopt` only sets allocator parameters; it is called at the
    // start of `main`, before any other thread exists. A refused setting
    // (return value 0) leaves glibc's default, which is correct too.
    unsafe {
        mallopt(M_MMAP_MAX, 0);
        mallopt(M_TRIM_THRESHOLD, 1 << 30);
        mallopt(M_ARENA_MAX, 1);
    }
}

/// Other platforms keep their allocator's defaults.
#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
pub fn keep_freed_memory() {}
