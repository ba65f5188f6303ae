//! CPU dispatch: which SIMD level the pair loops and the integrator may use (0 scalar, 1 AVX2,
//! 2 AVX-512), from what the CPU has, the `GRANSHEAR_SIMD` environment variable and
//! [`set_simd_cap`]. Every level gives the same bits, so the choice never changes a series.

/// The cap set by [`set_simd_cap`] (`u8::MAX`: none).
static SIMD_CAP: std::sync::atomic::AtomicU8 = std::sync::atomic::AtomicU8::new(u8::MAX);

/// Cap the SIMD level of every later step of this process (0 scalar, 1 AVX2, 2 AVX-512; None
/// lifts the cap): the explicit form of `GRANSHEAR_SIMD`, for a caller that runs the same
/// scenes on each level in turn (`granshear gate --simd`). It can only lower what the CPU and
/// `GRANSHEAR_SIMD` allow. Set it between runs, not during one.
pub fn set_simd_cap(level: Option<u8>) {
    SIMD_CAP.store(
        level.unwrap_or(u8::MAX),
        std::sync::atomic::Ordering::Relaxed,
    );
}

/// The highest SIMD level this CPU and `GRANSHEAR_SIMD` allow, ignoring [`set_simd_cap`].
pub fn simd_available() -> u8 {
    simd_base()
}

/// Name of a SIMD level: "scalar", "avx2", "avx512".
pub fn simd_name(level: u8) -> &'static str {
    match level {
        0 => "scalar",
        1 => "avx2",
        _ => "avx512",
    }
}

/// Which pair loop `crate::force::run_kernel` uses for the kernels that have a SIMD version: 0 scalar,
/// 1 AVX2 (four lanes), 2 AVX-512 (eight lanes; the default where the CPU has AVX-512F and
/// VL). The environment
/// variable `GRANSHEAR_SIMD=0` or `=1` caps the level (A/B measurements; decided once per
/// process), and [`set_simd_cap`] caps it further. All levels give the same bits, so the choice
/// does not affect results.
pub fn simd_level() -> u8 {
    simd_base().min(SIMD_CAP.load(std::sync::atomic::Ordering::Relaxed))
}

fn simd_base() -> u8 {
    static LEVEL: std::sync::OnceLock<u8> = std::sync::OnceLock::new();
    *LEVEL.get_or_init(|| {
        let cap = match std::env::var("GRANSHEAR_SIMD")
            .ok()
            .as_deref()
            .map(str::trim)
        {
            Some("0") => 0,
            Some("1") => 1,
            _ => 2,
        };
        let have = if has_avx512() {
            2
        } else if has_avx2_fma() {
            1
        } else {
            0
        };
        cap.min(have)
    })
}

/// Does the CPU have AVX2 and FMA (the four-lane loops)?
pub fn has_avx2_fma() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Does the CPU have AVX-512F and VL (the eight-lane loops, whose contact test compresses
/// 32-bit lanes) besides AVX2 and FMA?
pub fn has_avx512() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx512f")
            && std::arch::is_x86_feature_detected!("avx512vl")
            && has_avx2_fma()
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}
