//! Kernel evaluation cost: one call at a time (scalar) against the slice forms over SoA input,
//! which the compiler vectorises.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use springsph_kernels::{
    CubicSpline, KernelGradient, KernelLaplacian, Poly6, SmoothingKernel, Spiky, Viscosity,
    WendlandC2,
};
use std::hint::black_box;

const N: usize = 4096;

fn squared_distances(h: f32) -> Vec<f32> {
    (0..N)
        .map(|k| {
            let r = h * 1.1 * (k as f32 + 0.5) / N as f32;
            r * r
        })
        .collect()
}

fn bench_values<K: SmoothingKernel>(c: &mut Criterion) {
    let h = 0.02;
    let kernel = K::new(h).unwrap();
    let r2 = squared_distances(h);
    let mut out = vec![0.0f32; N];
    let mut group = c.benchmark_group(format!("kernel-value/{}", K::NAME));
    group.throughput(Throughput::Elements(N as u64));
    group.bench_function("scalar", |b| {
        b.iter(|| {
            for (o, &x) in out.iter_mut().zip(&r2) {
                *o = kernel.value_r2(black_box(x));
            }
            black_box(&out);
        })
    });
    group.bench_function("slice", |b| {
        b.iter(|| {
            kernel.values_r2(black_box(&r2), &mut out).unwrap();
            black_box(&out);
        })
    });
    group.finish();
}

fn bench_gradients<K: KernelGradient>(c: &mut Criterion) {
    let h = 0.02;
    let kernel = K::new(h).unwrap();
    let r2 = squared_distances(h);
    let mut out = vec![0.0f32; N];
    let mut group = c.benchmark_group(format!("kernel-gradient/{}", K::NAME));
    group.throughput(Throughput::Elements(N as u64));
    group.bench_function("scalar", |b| {
        b.iter(|| {
            for (o, &x) in out.iter_mut().zip(&r2) {
                *o = kernel.gradient_factor_r2(black_box(x));
            }
            black_box(&out);
        })
    });
    group.bench_function("slice", |b| {
        b.iter(|| {
            kernel
                .gradient_factors_r2(black_box(&r2), &mut out)
                .unwrap();
            black_box(&out);
        })
    });
    group.finish();
}

fn bench_laplacians<K: KernelLaplacian>(c: &mut Criterion) {
    let h = 0.02;
    let kernel = K::new(h).unwrap();
    let r2 = squared_distances(h);
    let mut out = vec![0.0f32; N];
    let mut group = c.benchmark_group("kernel-laplacian");
    group.throughput(Throughput::Elements(N as u64));
    group.bench_with_input(BenchmarkId::new("slice", K::NAME), &r2, |b, r2| {
        b.iter(|| {
            kernel.laplacians_r2(black_box(r2), &mut out).unwrap();
            black_box(&out);
        })
    });
    group.finish();
}

fn kernels(c: &mut Criterion) {
    bench_values::<Poly6>(c);
    bench_values::<Spiky>(c);
    bench_values::<CubicSpline>(c);
    bench_values::<WendlandC2>(c);
    bench_gradients::<Poly6>(c);
    bench_gradients::<Spiky>(c);
    bench_gradients::<CubicSpline>(c);
    bench_gradients::<WendlandC2>(c);
    bench_laplacians::<Poly6>(c);
    bench_laplacians::<Viscosity>(c);
}

criterion_group!(benches, kernels);
criterion_main!(benches);
