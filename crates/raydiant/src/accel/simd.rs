//! The SIMD level the traversal runs at, chosen once at run time, so that one binary serves every
//! x86-64 machine: the 8-wide AVX node test ([`crate::accel::bvh`]) where the CPU has AVX, the
//! two 4-wide SSE tests elsewhere. Both give the same bits (the same operations on each lane in
//! the same order), so the level changes speed, never an image. `RAYDIANT_SIMD=sse` in the
//! environment holds the traversal to SSE (to compare the two, or to rule the AVX path out).

use std::sync::atomic::{AtomicU8, Ordering};

/// 0: not decided yet; 1: SSE; 2: AVX.
static LEVEL: AtomicU8 = AtomicU8::new(0);

/// True when the walks run their AVX versions: the CPU has AVX and `RAYDIANT_SIMD` is not
/// `sse`. Decided on the first call; after that one relaxed load.
#[inline]
pub fn avx() -> bool {
    match LEVEL.load(Ordering::Relaxed) {
        0 => decide(),
        l => l == 2,
    }
}

#[cold]
fn decide() -> bool {
    let held = std::env::var("RAYDIANT_SIMD").is_ok_and(|v| v.eq_ignore_ascii_case("sse"));
    #[cfg(target_arch = "x86_64")]
    let avx = !held && std::arch::is_x86_feature_detected!("avx");
    #[cfg(not(target_arch = "x86_64"))]
    let avx = {
        let _ = held;
        false
    };
    LEVEL.store(if avx { 2 } else { 1 }, Ordering::Relaxed);
    avx
}

/// The level in words, for reports: `"avx"` or `"sse"`.
pub fn name() -> &'static str {
    if avx() {
        "avx"
    } else {
        "sse"
    }
}
