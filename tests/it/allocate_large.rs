//! Large problems: past 64 continuous half-widths the SCP's quasi-Newton curvature is diagonal (so
//! clarabel's `P` stays sparse); a separable problem of 200 half-widths with a closed-form optimum
//! (`tests/allocate_support`) must still be solved to 1e-6 from the default and the tightest start.

use crate::allocate_support::*;
use geartol::allocate::*;

#[test]
fn a_separable_problem_of_200_half_widths_is_solved_to_1e_6() {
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
            1e-6,
        );
        // the stop test bounds the cost's relative error (1e-11); the cost is flat at the optimum,
        // so a half-width's error is of order its square root times the conditioning. The KKT
        // polish that brings the small closed forms to 1e-7 is not kept on this path: with the
        // diagonal quasi-Newton curvature it does not converge in 12 Newton steps (measured from
        // the loosest start: t0 off by 1.24e-7 relative, the message says why)
        let t = a.half_widths();
        for i in 0..t.len() {
            assert_rel(&format!("{start:?} t{i}"), t[i], t_star[i], 1e-4);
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
