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
