//! Allocator settings of the process.

/// Makes freed large blocks stay with the allocator, for the next phase to
/// reuse, instead of going back to the system and returning as fresh pages.
///
/// glibc serves blocks above its mmap threshold (at most 32 MB) by `mmap`
/// and unmaps them when they are freed, so the next large block is faulted
/// in and zeroed by the kernel again, page by page. The pipeline allocates
/// and frees hundreds of megabytes per phase (assembly triplets, the
/// pattern of `K − σM`, factors, the Lanczos basis, residual blocks): on the
/// 122 760-DOF benchmark beam `ffr-reduce modes` took 5.3·10⁵ page faults and
/// 1.7 s of system time on two cores. With `mmap` off (`M_MMAP_MAX = 0`)
/// and the top of the heap returned only beyond 1 GiB (`M_TRIM_THRESHOLD`),
/// freed blocks are reused; peak memory grows by a few per cent.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
pub fn keep_freed_memory() {
    extern "C" {
        fn mallopt(param: i32, value: i32) -> i32;
    }
    // From glibc's <malloc.h>.
    const M_TRIM_THRESHOLD: i32 = -1;
    const M_MMAP_MAX: i32 = -4;
    // SAFETY: `mallopt` only sets allocator parameters; it is called at the
    // start of `main`, before any other thread exists. A refused setting
    // (return value 0) leaves glibc's default, which is correct too.
    unsafe {
        mallopt(M_MMAP_MAX, 0);
        mallopt(M_TRIM_THRESHOLD, 1 << 30);
    }
}

/// Other platforms keep their allocator's defaults.
#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
pub fn keep_freed_memory() {}
