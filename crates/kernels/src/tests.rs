//! Property tests of every kernel: normalisation, compact support, positivity, monotonicity,
//! bitwise antisymmetry of the gradient, and consistency of ∇W and ∇²W with finite differences.

use super::*;
use glam::Vec3;
use proptest::prelude::*;

/// ∫ W dV = 4π ∫₀ʰ W(r) r² dr by composite 5-point Gauss–Legendre quadrature in `f64` over
/// 512 equal sub-intervals (their boundaries include r = h/2, the cubic spline's joint). Interior
/// nodes only, so the singular value of `W_visc` at r = 0 is never evaluated.
fn integral_of_w<K: SmoothingKernel>(kernel: &K) -> f64 {
    const NODES: [f64; 5] = [
        -0.906_179_845_938_664,
        -0.538_469_310_105_683,
        0.0,
        0.538_469_310_105_683,
        0.906_179_845_938_664,
    ];
    const WEIGHTS: [f64; 5] = [
        0.236_926_885_056_189,
        0.478_628_670_499_366,
        0.568_888_888_888_889,
        0.478_628_670_499_366,
        0.236_926_885_056_189,
    ];
    let h = f64::from(kernel.support_radius());
    let intervals = 512;
    let width = h / f64::from(intervals);
    let mut sum = 0.0;
    for k in 0..intervals {
        let mid = (f64::from(k) + 0.5) * width;
        for (x, w) in NODES.iter().zip(WEIGHTS) {
            let r = mid + 0.5 * width * x;
            let r32 = r as f32;
            let value = f64::from(kernel.value_r2(r32 * r32));
            sum += w * 0.5 * width * value * r * r;
        }
    }
    4.0 * std::f64::consts::PI * sum
}

/// A reference magnitude of W for tolerances: W near the origin.
fn peak_value<K: SmoothingKernel>(kernel: &K) -> f32 {
    let r = 0.01 * kernel.support_radius();
    kernel.value_r2(r * r)
}

fn direction(theta: f32, phi: f32) -> Vec3 {
    Vec3::new(phi.sin() * theta.cos(), phi.sin() * theta.sin(), phi.cos())
}

fn check_value_properties<K: SmoothingKernel>(
    h: f32,
    a: f32,
    b: f32,
    outside: f32,
) -> Result<(), TestCaseError> {
    let kernel = K::new(h).unwrap();
    let integral = integral_of_w(&kernel);
    prop_assert!(
        (integral - 1.0).abs() <= 1e-3,
        "{}: ∫W dV = {integral} for h = {h}",
        K::NAME
    );
    // Compact support, including r = h exactly.
    prop_assert_eq!(kernel.value_r2(h * h), 0.0);
    let r_out = h * (1.0 + outside);
    prop_assert_eq!(kernel.value_r2(r_out * r_out), 0.0);
    // Positivity and monotonicity (to a few ulp of the kernel's peak).
    let (ra, rb) = if a <= b {
        (a * h, b * h)
    } else {
        (b * h, a * h)
    };
    let (wa, wb) = (kernel.value_r2(ra * ra), kernel.value_r2(rb * rb));
    prop_assert!(wa >= 0.0 && wb >= 0.0, "{}: negative W", K::NAME);
    let slack = 4.0 * f32::EPSILON * peak_value(&kernel);
    prop_assert!(
        wb <= wa + slack,
        "{}: W({rb}) = {wb} > W({ra}) = {wa} for h = {h}",
        K::NAME
    );
    Ok(())
}

fn check_gradient_properties<K: KernelGradient>(
    h: f32,
    frac: f32,
    dir: Vec3,
    outside: f32,
) -> Result<(), TestCaseError> {
    let kernel = K::new(h).unwrap();
    let r_vec = dir * (frac * h);
    // Bitwise antisymmetry.
    let g_pos = kernel.gradient(r_vec);
    let g_neg = kernel.gradient(-r_vec);
    for k in 0..3 {
        prop_assert_eq!(g_neg[k].to_bits(), (-g_pos[k]).to_bits(), "{}", K::NAME);
    }
    // Zero gradient outside the support.
    let mut at_support = dir * h;
    while at_support.length_squared() < h * h {
        at_support *= 1.0 + f32::EPSILON;
    }
    prop_assert_eq!(kernel.gradient(at_support), Vec3::ZERO);
    prop_assert_eq!(kernel.gradient(dir * (h * (1.0 + outside))), Vec3::ZERO);
    // dW/dr against a central difference of W in r (δ = 10⁻³ h).
    let r = frac * h;
    let delta = 1e-3 * h;
    let w_at = |x: f32| f64::from(kernel.value_r2(x * x));
    let fd = (w_at(r + delta) - w_at(r - delta)) / f64::from(2.0 * delta);
    let analytic = f64::from(kernel.gradient_factor_r2(r * r)) * f64::from(r);
    let scale = f64::from(peak_value(&kernel)) / f64::from(h);
    prop_assert!(
        (fd - analytic).abs() <= 1e-3 * scale + 1e-2 * analytic.abs(),
        "{}: dW/dr = {analytic}, finite difference {fd}, at r = {r}, h = {h}",
        K::NAME
    );
    Ok(())
}

fn check_laplacian<K: KernelGradient + KernelLaplacian>(
    h: f32,
    frac: f32,
    dir: Vec3,
) -> Result<(), TestCaseError> {
    let kernel = K::new(h).unwrap();
    let r_vec = dir * (frac * h);
    let delta = 1e-3 * h;
    let mut divergence = 0.0f64;
    for axis in [Vec3::X, Vec3::Y, Vec3::Z] {
        let plus = kernel.gradient(r_vec + axis * delta).dot(axis);
        let minus = kernel.gradient(r_vec - axis * delta).dot(axis);
        divergence += (f64::from(plus) - f64::from(minus)) / f64::from(2.0 * delta);
    }
    let laplacian = f64::from(kernel.laplacian(r_vec));
    let scale = f64::from(kernel.gradient(r_vec).length()) / f64::from(frac * h);
    prop_assert!(
        (divergence - laplacian).abs() <= 1e-2 * (scale + laplacian.abs()),
        "{}: ∇²W = {laplacian}, div ∇W = {divergence} at r = {} h, h = {h}",
        K::NAME,
        frac
    );
    // Zero outside the support.
    prop_assert_eq!(kernel.laplacian_r2(h * h), 0.0);
    Ok(())
}

fn support() -> impl Strategy<Value = f32> {
    // Log-uniform in [1e-3, 10] m.
    (-3.0f64..1.0).prop_map(|e| 10f64.powf(e) as f32)
}

fn angles() -> impl Strategy<Value = Vec3> {
    (0.0f32..std::f32::consts::TAU, 0.0f32..std::f32::consts::PI).prop_map(|(t, p)| direction(t, p))
}

macro_rules! kernel_value_tests {
    ($($name:ident: $kernel:ty,)*) => {$(
        proptest! {
            #[test]
            fn $name(h in support(), a in 0.0f32..1.0, b in 0.0f32..1.0, outside in 0.0f32..10.0) {
                check_value_properties::<$kernel>(h, a, b, outside)?;
            }
        }
    )*};
}

macro_rules! kernel_gradient_tests {
    ($($name:ident: $kernel:ty, $lo:expr;)*) => {$(
        proptest! {
            #[test]
            fn $name(h in support(), frac in $lo..0.95f32, dir in angles(), outside in 0.0f32..10.0) {
                check_gradient_properties::<$kernel>(h, frac, dir, outside)?;
            }
        }
    )*};
}

kernel_value_tests! {
    poly6_value_properties: Poly6,
    spiky_value_properties: Spiky,
    viscosity_value_properties: Viscosity,
    cubic_spline_value_properties: CubicSpline,
    wendland_value_properties: WendlandC2,
}

kernel_gradient_tests! {
    poly6_gradient_properties: Poly6, 0.02f32;
    spiky_gradient_properties: Spiky, 0.02f32;
    viscosity_gradient_properties: Viscosity, 0.2f32;
    cubic_spline_gradient_properties: CubicSpline, 0.02f32;
    wendland_gradient_properties: WendlandC2, 0.02f32;
}

proptest! {
    #[test]
    fn poly6_laplacian_is_divergence_of_gradient(h in support(), frac in 0.05f32..0.95, dir in angles()) {
        check_laplacian::<Poly6>(h, frac, dir)?;
    }

    #[test]
    fn viscosity_laplacian_is_divergence_of_gradient(h in support(), frac in 0.2f32..0.95, dir in angles()) {
        check_laplacian::<Viscosity>(h, frac, dir)?;
    }

    #[test]
    fn slice_forms_match_scalar_forms(h in support(), fracs in proptest::collection::vec(0.0f32..1.5, 0..64)) {
        let poly6 = Poly6::new(h).unwrap();
        let spiky = Spiky::new(h).unwrap();
        let r2: Vec<f32> = fracs.iter().map(|f| (f * h) * (f * h)).collect();
        let mut out = vec![0.0; r2.len()];
        poly6.values_r2(&r2, &mut out).unwrap();
        for (x, o) in r2.iter().zip(&out) {
            prop_assert_eq!(o.to_bits(), poly6.value_r2(*x).to_bits());
        }
        spiky.gradient_factors_r2(&r2, &mut out).unwrap();
        for (x, o) in r2.iter().zip(&out) {
            prop_assert_eq!(o.to_bits(), spiky.gradient_factor_r2(*x).to_bits());
        }
        poly6.laplacians_r2(&r2, &mut out).unwrap();
        for (x, o) in r2.iter().zip(&out) {
            prop_assert_eq!(o.to_bits(), poly6.laplacian_r2(*x).to_bits());
        }
    }

    /// The four-lane forms equal the scalar ones bit for bit, at 0, at the support radius
    /// and in between.
    #[test]
    fn four_lane_forms_match_scalar_forms(
        h in support(),
        fracs in proptest::collection::vec(
            prop_oneof![3 => 0.0f32..1.5, 1 => Just(0.0f32), 1 => Just(0.5f32), 1 => Just(1.0f32)],
            4,
        ),
    ) {
        let poly6 = Poly6::new(h).unwrap();
        let spiky = Spiky::new(h).unwrap();
        let viscosity = Viscosity::new(h).unwrap();
        let r2: Vec<f32> = fracs.iter().map(|f| (f * h) * (f * h)).collect();
        let lanes = glam::Vec4::from_slice(&r2);
        let cubic = CubicSpline::new(h).unwrap();
        let batches = [
            poly6.value_r2_x4(lanes),
            spiky.gradient_factor_r2_x4(lanes),
            viscosity.laplacian_r2_x4(lanes),
            cubic.value_r2_x4(lanes),
            cubic.gradient_factor_r2_x4(lanes),
        ];
        for (lane, &x) in r2.iter().enumerate() {
            let scalars = [
                poly6.value_r2(x),
                spiky.gradient_factor_r2(x),
                viscosity.laplacian_r2(x),
                cubic.value_r2(x),
                cubic.gradient_factor_r2(x),
            ];
            for (batch, scalar) in batches.iter().zip(scalars) {
                prop_assert_eq!(batch.to_array()[lane].to_bits(), scalar.to_bits());
            }
        }
    }
}

/// The eight-lane forms of `r2` (cubic value, cubic gradient factor, viscosity Laplacian)
/// where the processor has AVX, else `None` (the test then has nothing to compare).
#[cfg(target_arch = "x86_64")]
#[multiversion::multiversion(targets("x86_64+avx"))]
fn eight_lane_forms(
    cubic: &CubicSpline,
    viscosity: &Viscosity,
    r2: [f32; 8],
) -> Option<[[f32; 8]; 3]> {
    multiversion::target::match_target! {
        "x86_64+avx" => {
            let lanes: std::arch::x86_64::__m256 = bytemuck::cast(r2);
            // SAFETY: compiled only where AVX is enabled: into the clone that multiversion
            // calls where the processor has it, or into a build that enables it everywhere.
            #[allow(unused_unsafe)]
            let forms = unsafe {
                [
                    cubic.value_r2_x8(lanes),
                    cubic.gradient_factor_r2_x8(lanes),
                    viscosity.laplacian_r2_x8(lanes),
                ]
            };
            Some(forms.map(bytemuck::cast))
        }
        _ => {
            let _ = (cubic, viscosity, r2);
            None
        }
    }
}

#[cfg(target_arch = "x86_64")]
proptest! {
    /// The eight-lane forms equal the four-lane ones bit for bit, lane by lane, at 0, at the
    /// support radius, at the cubic spline's joint (q = ½) and in between.
    #[test]
    fn eight_lane_forms_match_four_lane_forms(
        h in support(),
        fracs in proptest::collection::vec(
            prop_oneof![3 => 0.0f32..1.5, 1 => Just(0.0f32), 1 => Just(0.5f32), 1 => Just(1.0f32)],
            8,
        ),
    ) {
        let cubic = CubicSpline::new(h).unwrap();
        let viscosity = Viscosity::new(h).unwrap();
        let r2: [f32; 8] = std::array::from_fn(|k| (fracs[k] * h) * (fracs[k] * h));
        if let Some([values, factors, laplacians]) = eight_lane_forms(&cubic, &viscosity, r2) {
            for half in 0..2 {
                let lanes = glam::Vec4::from_slice(&r2[4 * half..]);
                let four = [
                    cubic.value_r2_x4(lanes).to_array(),
                    cubic.gradient_factor_r2_x4(lanes).to_array(),
                    viscosity.laplacian_r2_x4(lanes).to_array(),
                ];
                for (eight, four) in [values, factors, laplacians].iter().zip(four) {
                    for k in 0..4 {
                        prop_assert_eq!(eight[4 * half + k].to_bits(), four[k].to_bits());
                    }
                }
            }
        }
    }
}

#[test]
fn bad_support_radius_is_an_error() {
    for h in [0.0, -1.0, f32::NAN, f32::INFINITY] {
        assert!(matches!(
            Poly6::new(h),
            Err(KernelError::InvalidSupportRadius(_))
        ));
        assert!(WendlandC2::new(h).is_err());
    }
}

#[test]
fn mismatched_slices_are_an_error() {
    let k = CubicSpline::new(1.0).unwrap();
    let mut out = [0.0; 2];
    assert_eq!(
        k.values_r2(&[0.0; 3], &mut out),
        Err(KernelError::LengthMismatch {
            input: 3,
            output: 2
        })
    );
}

#[test]
fn gradient_at_origin_is_zero_not_nan() {
    assert_eq!(Spiky::new(0.1).unwrap().gradient(Vec3::ZERO), Vec3::ZERO);
    assert_eq!(
        Viscosity::new(0.1).unwrap().gradient(Vec3::ZERO),
        Vec3::ZERO
    );
    assert_eq!(
        CubicSpline::new(0.1).unwrap().gradient(Vec3::ZERO),
        Vec3::ZERO
    );
}

#[test]
fn known_values_at_origin() {
    // W_poly6(0) = 315/(64π h³); W_spiky(0) = 15/(π h³).
    let h = 0.5f64;
    let p = Poly6::new(h as f32).unwrap().value_r2(0.0);
    let s = Spiky::new(h as f32).unwrap().value_r2(0.0);
    let pi = std::f64::consts::PI;
    assert!((f64::from(p) - 315.0 / (64.0 * pi * h.powi(3))).abs() < 1e-5);
    assert!((f64::from(s) - 15.0 / (pi * h.powi(3))).abs() < 1e-5);
}
