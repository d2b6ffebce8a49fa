//! # handctl-fpu
//!
//! The one floating-point instruction of the Cortex-M4F that safe `no_std`
//! Rust cannot reach: `vsqrt.f32`. `core` has no `f32::sqrt` without `std`,
//! and the `libm` crate's `sqrtf` is a software routine (about 60
//! instructions and a 256-byte table on the M4F) where the FPU answers in
//! one instruction (14 cycles).
//!
//! This crate keeps the `unsafe` of the inline assembly out of
//! `handctl-core`, which forbids it.
//!
//! ## Promise
//!
//! [`sqrt`] is IEEE 754's correctly rounded square root on every target:
//! the instruction on Arm targets with a hardware FPU (`eabihf`), `libm`'s
//! `sqrtf` elsewhere. Both round correctly, so the host and the target get
//! the same bits for every input, NaN and negative inputs giving NaN.
#![no_std]
#![deny(unsafe_code)]

/// The correctly rounded square root of `x` (NaN for `x < 0` and NaN).
///
/// Exact to half an ulp (IEEE 754 rounding to nearest); one `vsqrt.f32` on
/// the Cortex-M4F.
#[inline]
#[must_use]
pub fn sqrt(x: f32) -> f32 {
    #[cfg(all(target_arch = "arm", target_abi = "eabihf"))]
    {
        // SAFETY: `handctl_vsqrt` (below) is `vsqrt.f32 s0, s0; bx lr`: it
        // follows the hard-float procedure call standard (argument and
        // result in s0), touches no memory and no other register.
        #[allow(unsafe_code)]
        unsafe {
            instruction::handctl_vsqrt(x)
        }
    }
    #[cfg(not(all(target_arch = "arm", target_abi = "eabihf")))]
    {
        libm::sqrtf(x)
    }
}

// `core::arch::asm!` cannot name the FPU's registers on this target
// without the unstable `vfp2` target feature; a two-instruction function in
// assembly, called with the hard-float ABI, can.
#[cfg(all(target_arch = "arm", target_abi = "eabihf"))]
#[allow(unsafe_code)]
mod instruction {
    core::arch::global_asm!(
        ".section .text.handctl_vsqrt,\"ax\",%progbits",
        ".global handctl_vsqrt",
        ".type handctl_vsqrt,%function",
        ".fpu fpv4-sp-d16",
        ".thumb_func",
        "handctl_vsqrt:",
        "    vsqrt.f32 s0, s0",
        "    bx lr",
        ".size handctl_vsqrt, . - handctl_vsqrt",
    );

    unsafe extern "C" {
        pub(crate) fn handctl_vsqrt(x: f32) -> f32;
    }
}

#[cfg(test)]
mod tests {
    use super::sqrt;

    #[test]
    fn correctly_rounded() {
        for x in [
            0.0f32,
            1.0,
            2.0,
            0.5,
            1e-38,
            3.4e38,
            123.456,
            f32::MIN_POSITIVE,
        ] {
            let root = sqrt(x);
            let exact = f64::from(x).sqrt();
            // The f32 nearest the exact root: no f32 neighbour is closer.
            let below = f32::from_bits(root.to_bits().saturating_sub(1));
            let above = f32::from_bits(root.to_bits() + 1);
            let error = (f64::from(root) - exact).abs();
            assert!(error <= (f64::from(below) - exact).abs(), "{x}");
            assert!(error <= (f64::from(above) - exact).abs(), "{x}");
        }
        assert!(sqrt(-1.0).is_nan());
        assert!(sqrt(f32::NAN).is_nan());
        assert_eq!(sqrt(f32::INFINITY), f32::INFINITY);
    }
}
