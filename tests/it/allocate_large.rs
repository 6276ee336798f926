//! Large problems: past 64 continuous half-widths the SCP's quasi-Newton curvature is diagonal (so
//! clarabel's `P` stays sparse); a separable problem of 200 half-widths with a closed-form optimum
//! (`tests/allocate_support`) must still be solved from the default and the tightest start, its cost
//! and half-widths to 1e-7 relative: the KKT polish (`src/allocate/polish.rs`) is kept there with
//! the differenced curvature, where the diagonal quasi-Newton estimate does not converge.

use crate::allocate_support::*;
use geartol::allocate::*;

#[test]
fn a_separable_problem_of_200_half_widths_is_solved_to_1e_7() {
    let (p, bound, t_star, c_star) = separable_squares(200);
    for start in [Start::Loosest, Start::Tightest] {
        let settings = AllocSettings {
            start: start.clone(),
            ..AllocSettings::default()
        };
        let a = allocate(&p, &bound, &settings).unwrap();
        assert_eq!(a.status, Status::Optimal, "{start:?}: {}", a.message);
        assert_rel(
            &format!("{start:?} cost"),
            a.total_cost.unwrap(),
            c_star,
            1e-7,
        );
        // the SCP's stop test bounds the cost's relative error (1e-11) and leaves the half-widths
        // near its square root (t0 was 1.24e-7 off with the quasi-Newton polish not kept); the
        // Newton steps on the KKT system with the differenced curvature finish them
        assert!(
            a.message
                .contains("KKT Newton steps with the differenced curvature"),
            "{start:?}: {}",
            a.message
        );
        let t = a.half_widths();
        for i in 0..t.len() {
            assert_rel(&format!("{start:?} t{i}"), t[i], t_star[i], 1e-7);
        }
        let sp = a.constraints[0].shadow_price.unwrap();
        // ∂C*/∂L: C* ∝ L^(−1/2) here (t ∝ √L), so ∂C*/∂L = −C*/(2L)
        let limit = p.constraints()[0].limit;
        assert_rel(
            &format!("{start:?} shadow price"),
            sp,
            -c_star / (2.0 * limit),
            1e-5,
        );
    }
}
