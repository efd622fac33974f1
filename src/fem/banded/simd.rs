//! Runtime choice of instruction set for the kernels whose loops vectorise across independent
//! lanes: AVX2 and FMA where the CPU has them, the baseline otherwise. No reassociation, and a
//! fused multiply–add only where the code asks for one (`f64::mul_add`, one correctly rounded
//! operation on every path: without FMA the library's exact `fma`), so results are bitwise the
//! same on every path.

#[inline(always)]
pub fn dispatch<F: FnMut()>(mut f: F) {
    #[cfg(target_arch = "x86_64")]
    if has_fma() {
        // SAFETY: the CPU supports AVX2 and FMA (checked just above).
        unsafe { avx2(&mut f) };
        return;
    }
    f()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn avx2<F: FnMut()>(f: &mut F) {
    f()
}

/// Whether the CPU has AVX2 and FMA (for the kernels compiled with `mul_add` as one
/// instruction).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn has_fma() -> bool {
    std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
}
