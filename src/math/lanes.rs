//! The elementary functions over `L` lanes at once: each lane gets exactly
//! the bits of the scalar function (the loops below apply that function lane
//! by lane; inside code compiled for AVX-512 or AVX2 they become vector
//! instructions, see `crate::lanes`).

/// exp of every lane.
#[inline(always)]
pub fn exp<const L: usize>(x: &[f64; L]) -> [f64; L] {
    let mut out = [0.0; L];
    for (o, &v) in out.iter_mut().zip(x) {
        *o = super::exp(v);
    }
    out
}

/// tanh of every lane.
///
/// When every lane is past the cap (|x| > 20, NaN is not), each lane's
/// scalar `tanh` is ±1 exactly: t = e⁻⁴⁰ ≈ 4·10⁻¹⁸ is below half an ulp of
/// 1, so 1 − t and 1 + t both round to 1 (the test
/// `saturated_tanh_is_exactly_one` checks it). The batch then takes ±1
/// without its exp and division: the friction term's tanh(ν/ε), ε = 10⁻³,
/// is saturated whenever |ν| > 0.02 in every lane of the batch.
#[inline(always)]
pub fn tanh<const L: usize>(x: &[f64; L]) -> [f64; L] {
    let mut saturated = true;
    for &v in x {
        saturated &= v.abs() > super::exp::TANH_CAP;
    }
    if saturated {
        return std::array::from_fn(|i| 1.0f64.copysign(x[i]));
    }
    let mut out = [0.0; L];
    for (o, &v) in out.iter_mut().zip(x) {
        *o = super::tanh(v);
    }
    out
}

/// (sin, cos) of every lane.
#[inline(always)]
pub fn sin_cos<const L: usize>(x: &[f64; L]) -> ([f64; L], [f64; L]) {
    let mut s = [0.0; L];
    let mut c = [0.0; L];
    for i in 0..L {
        (s[i], c[i]) = super::sin_cos(x[i]);
    }
    (s, c)
}

/// The lane functions compiled for AVX-512F, AVX2 and the baseline, for
/// tests: every version must give the scalar bits.
#[cfg(test)]
pub mod dispatch {
    /// Which instruction set a call used.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub enum Isa {
        /// AVX-512F (8 f64 per vector).
        Avx512,
        /// AVX2 (4 f64 per vector).
        Avx2,
        /// Whatever the build's baseline target offers (SSE2 on x86-64).
        Portable,
    }

    /// The instruction sets this CPU can run, best first.
    pub fn available() -> Vec<Isa> {
        let mut v = Vec::new();
        #[cfg(target_arch = "x86_64")]
        {
            if std::is_x86_feature_detected!("avx512f") {
                v.push(Isa::Avx512);
            }
            if std::is_x86_feature_detected!("avx2") {
                v.push(Isa::Avx2);
            }
        }
        v.push(Isa::Portable);
        v
    }

    macro_rules! dispatched {
        ($name:ident, $avx512:ident, $avx2:ident, $f:path) => {
            /// The lane function applied to slices of 8-lane groups with the given instruction set.
            pub fn $name(isa: Isa, x: &[[f64; 8]], out: &mut [[f64; 8]]) {
                #[inline(always)]
                fn body(x: &[[f64; 8]], out: &mut [[f64; 8]]) {
                    for (o, v) in out.iter_mut().zip(x) {
                        *o = $f(v);
                    }
                }
                #[cfg(target_arch = "x86_64")]
                #[target_feature(enable = "avx512f")]
                unsafe fn $avx512(x: &[[f64; 8]], out: &mut [[f64; 8]]) {
                    body(x, out)
                }
                #[cfg(target_arch = "x86_64")]
                #[target_feature(enable = "avx2")]
                unsafe fn $avx2(x: &[[f64; 8]], out: &mut [[f64; 8]]) {
                    body(x, out)
                }
                match isa {
                    #[cfg(target_arch = "x86_64")]
                    // SAFETY: `available` only offers what the CPU has.
                    Isa::Avx512 if available().contains(&Isa::Avx512) => unsafe { $avx512(x, out) },
                    #[cfg(target_arch = "x86_64")]
                    // SAFETY: as above.
                    Isa::Avx2 if available().contains(&Isa::Avx2) => unsafe { $avx2(x, out) },
                    _ => body(x, out),
                }
            }
        };
    }

    dispatched!(exp, exp_avx512, exp_avx2, super::exp);
    dispatched!(tanh, tanh_avx512, tanh_avx2, super::tanh);

    /// sin_cos per lane with the given instruction set: `out` gets sin, `out_cos` cos.
    pub fn sin_cos(isa: Isa, x: &[[f64; 8]], out: &mut [[f64; 8]], out_cos: &mut [[f64; 8]]) {
        #[inline(always)]
        fn body(x: &[[f64; 8]], out: &mut [[f64; 8]], out_cos: &mut [[f64; 8]]) {
            for ((s, c), v) in out.iter_mut().zip(out_cos.iter_mut()).zip(x) {
                (*s, *c) = super::sin_cos(v);
            }
        }
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx512f")]
        unsafe fn avx512(x: &[[f64; 8]], out: &mut [[f64; 8]], out_cos: &mut [[f64; 8]]) {
            body(x, out, out_cos)
        }
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx2")]
        unsafe fn avx2(x: &[[f64; 8]], out: &mut [[f64; 8]], out_cos: &mut [[f64; 8]]) {
            body(x, out, out_cos)
        }
        match isa {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `available` only offers what the CPU has.
            Isa::Avx512 if available().contains(&Isa::Avx512) => unsafe { avx512(x, out, out_cos) },
            #[cfg(target_arch = "x86_64")]
            // SAFETY: as above.
            Isa::Avx2 if available().contains(&Isa::Avx2) => unsafe { avx2(x, out, out_cos) },
            _ => body(x, out, out_cos),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::dispatch::{self, Isa};

    /// 8-lane groups covering the simulation's ranges, with edge values.
    fn inputs(lo: f64, hi: f64) -> Vec<[f64; 8]> {
        let n = 4096;
        let mut v: Vec<[f64; 8]> = (0..n)
            .map(|g| {
                std::array::from_fn(|i| lo + (hi - lo) * ((g * 8 + i) as f64 / (n * 8) as f64))
            })
            .collect();
        v.push([
            0.0,
            -0.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            1e-300,
            -800.0,
            800.0,
        ]);
        v
    }

    fn same_bits(a: &[[f64; 8]], scalar: impl Fn(f64) -> f64, x: &[[f64; 8]]) {
        for (ga, gx) in a.iter().zip(x) {
            for (va, vx) in ga.iter().zip(gx) {
                assert_eq!(va.to_bits(), scalar(*vx).to_bits(), "x = {vx}");
            }
        }
    }

    #[test]
    fn a_saturated_batch_takes_the_scalar_bits() {
        let all_out = [
            20.5,
            -20.5,
            1e300,
            -1e300,
            f64::INFINITY,
            f64::NEG_INFINITY,
            21.0,
            -37.0,
        ];
        // One lane inside the cap, one NaN: the batch computes every lane.
        let one_in = [20.5, -20.5, 1e300, -1e300, f64::INFINITY, 19.0, 21.0, -37.0];
        let one_nan = [
            20.5,
            -20.5,
            1e300,
            -1e300,
            f64::INFINITY,
            f64::NAN,
            21.0,
            -37.0,
        ];
        for x in [all_out, one_in, one_nan] {
            for (v, out) in x.iter().zip(super::tanh(&x)) {
                assert_eq!(out.to_bits(), super::super::tanh(*v).to_bits(), "x = {v}");
            }
        }
    }

    #[test]
    fn every_instruction_set_gives_the_scalar_bits() {
        let isas = dispatch::available();
        assert!(isas.contains(&Isa::Portable));
        for isa in isas {
            let x = inputs(-750.0, 750.0);
            let mut out = vec![[0.0; 8]; x.len()];
            dispatch::exp(isa, &x, &mut out);
            same_bits(&out, super::super::exp, &x);
            let x = inputs(-25.0, 25.0);
            dispatch::tanh(isa, &x, &mut out);
            same_bits(&out, super::super::tanh, &x);
            let x = inputs(-3000.0, 3000.0);
            let mut out_cos = vec![[0.0; 8]; x.len()];
            dispatch::sin_cos(isa, &x, &mut out, &mut out_cos);
            same_bits(&out, super::super::sin, &x);
            same_bits(&out_cos, super::super::cos, &x);
        }
    }
}
