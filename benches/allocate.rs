//! Allocator benchmark: time per solve of the 4-variable oracle problems of docs/costs.md §1.3, with the
//! clarabel share of the time, SCP iterations, clarabel solves and bound evaluations per solve.
//!
//! `cargo bench --bench allocate` (criterion timings, then a summary table on stdout).
// index loops mirror the formulas being checked
#![allow(clippy::needless_range_loop)]

use std::convert::Infallible;
use std::hint::black_box;
use std::time::Instant;

use criterion::{criterion_group, Criterion};
use geartol::allocate::*;

#[path = "../tests/allocate_common.rs"]
mod common;

type Bounds = FnBounds<fn(&[f64], &[f64], &mut [f64], &mut [Vec<f64>]) -> Result<(), Infallible>>;

fn wc(s: &[f64; 4], t: &[f64], v: &mut [f64], g: &mut [Vec<f64>]) {
    v[0] = (0..4).map(|i| s[i] * t[i]).sum();
    g[0][..4].copy_from_slice(s);
}

fn rss(s: &[f64; 4], t: &[f64], v: &mut [f64], g: &mut [Vec<f64>]) {
    let r = (0..4).map(|i| (s[i] * t[i]).powi(2)).sum::<f64>().sqrt();
    v[0] = r;
    for i in 0..4 {
        g[0][i] = s[i] * s[i] * t[i] / r;
    }
}

const UNIT: [f64; 4] = [1.0; 4];
const CHASE_S: [f64; 4] = [1.0, 1.0, 2.0, 0.5];

fn wc_unit(_c: &[f64], t: &[f64], v: &mut [f64], g: &mut [Vec<f64>]) -> Result<(), Infallible> {
    wc(&UNIT, t, v, g);
    Ok(())
}
fn rss_unit(_c: &[f64], t: &[f64], v: &mut [f64], g: &mut [Vec<f64>]) -> Result<(), Infallible> {
    rss(&UNIT, t, v, g);
    Ok(())
}
fn wc_chase(_c: &[f64], t: &[f64], v: &mut [f64], g: &mut [Vec<f64>]) -> Result<(), Infallible> {
    wc(&CHASE_S, t, v, g);
    Ok(())
}
fn rss_chase(_c: &[f64], t: &[f64], v: &mut [f64], g: &mut [Vec<f64>]) -> Result<(), Infallible> {
    rss(&CHASE_S, t, v, g);
    Ok(())
}

fn problem(costs: Vec<CostModel>, t_max: f64, limit: f64) -> Problem {
    let params = costs
        .into_iter()
        .enumerate()
        .map(|(i, c)| Parameter::continuous(format!("x{i}"), "mm", 0.0, 1e-4, t_max, c))
        .collect();
    Problem::new(params, vec![Constraint::upper("stack", limit)]).unwrap()
}

fn cases() -> Vec<(&'static str, Problem, Bounds, f64)> {
    let recip_sq: Vec<CostModel> = [1e-4, 2e-4, 4e-4, 8e-4]
        .iter()
        .map(|&b| CostModel::Power { a: 0.0, b, k: 2.0 })
        .collect();
    let chase: Vec<CostModel> = [(0.02, 1.0), (0.03, 1.0), (0.015, 1.5), (0.04, 0.8)]
        .iter()
        .map(|&(b, k)| {
            if k == 1.0 {
                CostModel::Reciprocal { a: 1.0, b }
            } else {
                CostModel::Power { a: 1.0, b, k }
            }
        })
        .collect();
    let speckhart: Vec<CostModel> = [(10.0, 30.0), (8.0, 25.0), (6.0, 20.0), (4.0, 15.0)]
        .iter()
        .map(|&(a, b)| CostModel::Exponential { a, b, offset: 0.0 })
        .collect();
    vec![
        (
            "recip_sq_wc",
            problem(recip_sq.clone(), 0.1, 0.1),
            FnBounds::new(1, wc_unit as _),
            1.999268,
        ),
        (
            "recip_sq_rss",
            problem(recip_sq, 0.1, 0.1),
            FnBounds::new(1, rss_unit as _),
            0.524558,
        ),
        (
            "chase_wc",
            problem(chase.clone(), 0.1, 0.1),
            FnBounds::new(1, wc_chase as _),
            11.022769,
        ),
        (
            "chase_rss",
            problem(chase, 0.1, 0.1),
            FnBounds::new(1, rss_chase as _),
            7.598761,
        ),
        (
            "speckhart_wc",
            problem(speckhart, 0.2, 0.2),
            FnBounds::new(1, wc_unit as _),
            8.159757,
        ),
    ]
}

fn bench(c: &mut Criterion) {
    let settings = AllocSettings::default();
    let mut group = c.benchmark_group("allocate");
    for (name, p, m, _) in cases() {
        group.bench_function(name, |b| {
            b.iter(|| allocate(black_box(&p), &m, &settings).unwrap())
        });
    }
    group.finish();
}

fn summary() {
    let settings = AllocSettings::default();
    println!(
        "\n{:<14} {:>11} {:>9} {:>10} {:>6} {:>8} {:>6} {:>11}",
        "problem", "C*", "rel.err", "time/solve", "SCP it", "clarabel", "evals", "clarabel %"
    );
    for (name, p, m, oracle) in cases() {
        let reps = 200;
        let mut cl = 0.0;
        let t0 = Instant::now();
        let mut last = None;
        for _ in 0..reps {
            let a = allocate(&p, &m, &settings).unwrap();
            cl += a.clarabel_time_s;
            last = Some(a);
        }
        let wall = t0.elapsed().as_secs_f64();
        let a = last.unwrap();
        let c = a.total_cost.unwrap();
        println!(
            "{:<14} {:>11.6} {:>9.1e} {:>8.0} µs {:>6} {:>8} {:>6} {:>10.0} %",
            name,
            c,
            (c - oracle).abs() / oracle,
            wall / reps as f64 * 1e6,
            a.iterations,
            a.clarabel_solves,
            a.bound_evaluations,
            100.0 * cl / wall
        );
    }
}

/// One solve each of the separable problem of `tests/allocate_common.rs` at large `n` (the limited
/// quasi-Newton path past `n = 64`), and without quasi-Newton for reference.
fn large_n_summary() {
    println!(
        "\n{:<22} {:>11} {:>9} {:>10} {:>6} {:>8}",
        "separable problem", "C*", "rel.err", "time", "SCP it", "clarabel"
    );
    for n in [200, 800] {
        for quasi_newton in [true, false] {
            let (p, m, _, oracle) = common::separable_squares(n);
            let settings = AllocSettings {
                quasi_newton,
                ..AllocSettings::default()
            };
            let t0 = Instant::now();
            let a = allocate(&p, &m, &settings).unwrap();
            let wall = t0.elapsed().as_secs_f64();
            let c = a.total_cost.unwrap();
            println!(
                "{:<22} {:>11.6} {:>9.1e} {:>8.2} s {:>6} {:>8}",
                format!("n = {n}{}", if quasi_newton { "" } else { ", no QN" }),
                c,
                (c - oracle).abs() / oracle,
                wall,
                a.iterations,
                a.clarabel_solves
            );
        }
    }
}

criterion_group!(benches, bench);

fn main() {
    benches();
    Criterion::default().configure_from_args().final_summary();
    summary();
    large_n_summary();
}
