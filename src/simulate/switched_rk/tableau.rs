//! The two Runge–Kutta 5(4) pairs of [`super`]: coefficients, error weights and power-basis dense
//! output weights, as compile-time constants (one stepper is compiled per pair).

/// The Runge–Kutta pair.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Tsitouras 5(4) (default).
    #[default]
    Tsit5,
    /// Dormand–Prince 5(4).
    Dopri5,
}

/// A 7-stage FSAL 5(4) pair: nodes c, stage matrix a (row 7 = the weights b), error weights e
/// (b − b̂) and the power-basis dense-output weights q[i][m − 1].
pub(super) struct Tableau {
    pub(super) c: [f64; 7],
    pub(super) a: [[f64; 7]; 7],
    pub(super) e: [f64; 7],
    pub(super) q: [[f64; 4]; 7],
}

impl Method {
    #[cfg(test)]
    pub(super) fn tableau(self) -> &'static Tableau {
        match self {
            Method::Tsit5 => &TSIT5,
            Method::Dopri5 => &DOPRI5,
        }
    }
}

/// A pair as a type, so that [`integrate_with`] is compiled once per tableau with its coefficients
/// as constants (the stage loops unroll and the zero coefficients fold away).
pub(super) trait Pair {
    const TAB: Tableau;
}
pub(super) struct Tsit5Pair;
impl Pair for Tsit5Pair {
    const TAB: Tableau = TSIT5;
}
pub(super) struct Dopri5Pair;
impl Pair for Dopri5Pair {
    const TAB: Tableau = DOPRI5;
}

// Dormand–Prince RK5(4)7M (HNW I, Table 5.2) and the dense-output weights d of DOPRI5. Hairer's
// extension y(θ) = y + θ(c1 + (1−θ)(c2 + θ(c3 + (1−θ)c4))) with c1 = hΣb k, c2 = h k1 − c1,
// c3 = c1 − h k7 − c2, c4 = hΣd k is, in the power basis, q1 = δ_1, q2 = 3b − 2δ_1 − δ_7 + d,
// q3 = −2b + δ_1 + δ_7 − 2d, q4 = d.
const DP_B: [f64; 7] = [
    35.0 / 384.0,
    0.0,
    500.0 / 1113.0,
    125.0 / 192.0,
    -2187.0 / 6784.0,
    11.0 / 84.0,
    0.0,
];
const DP_D: [f64; 7] = [
    -12715105075.0 / 11282082432.0,
    0.0,
    87487479700.0 / 32700410799.0,
    -10690763975.0 / 1880347072.0,
    701980252875.0 / 199316789632.0,
    -1453857185.0 / 822651844.0,
    69997945.0 / 29380423.0,
];

const fn dp_q(i: usize) -> [f64; 4] {
    let d1 = if i == 0 { 1.0 } else { 0.0 };
    let d7 = if i == 6 { 1.0 } else { 0.0 };
    let (b, d) = (DP_B[i], DP_D[i]);
    [
        d1,
        3.0 * b - 2.0 * d1 - d7 + d,
        -2.0 * b + d1 + d7 - 2.0 * d,
        d,
    ]
}

const DOPRI5: Tableau = Tableau {
    c: [0.0, 0.2, 0.3, 0.8, 8.0 / 9.0, 1.0, 1.0],
    a: [
        [0.0; 7],
        [0.2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0, 0.0],
        [
            19372.0 / 6561.0,
            -25360.0 / 2187.0,
            64448.0 / 6561.0,
            -212.0 / 729.0,
            0.0,
            0.0,
            0.0,
        ],
        [
            9017.0 / 3168.0,
            -355.0 / 33.0,
            46732.0 / 5247.0,
            49.0 / 176.0,
            -5103.0 / 18656.0,
            0.0,
            0.0,
        ],
        DP_B,
    ],
    e: [
        71.0 / 57600.0,
        0.0,
        -71.0 / 16695.0,
        71.0 / 1920.0,
        -17253.0 / 339200.0,
        22.0 / 525.0,
        -1.0 / 40.0,
    ],
    q: [
        dp_q(0),
        dp_q(1),
        dp_q(2),
        dp_q(3),
        dp_q(4),
        dp_q(5),
        dp_q(6),
    ],
};

// Tsitouras (2011), Table 1, and his interpolant b_i(θ) (the factored forms below, expanded to the
// power basis); a_i1 = c_i − Σ_{j>1} a_ij.
const TS_C: [f64; 7] = [0.0, 0.161, 0.327, 0.9, 0.980_025_540_904_509_7, 1.0, 1.0];
const TS_A32: f64 = 0.335_480_655_492_357;
const TS_A42: f64 = -6.359_448_489_975_075;
const TS_A43: f64 = 4.362_295_432_869_581;
const TS_A52: f64 = -11.748_883_564_062_83;
const TS_A53: f64 = 7.495_539_342_889_836;
const TS_A54: f64 = -0.092_495_066_361_755_25;
const TS_A62: f64 = -12.920_969_317_847_11;
const TS_A63: f64 = 8.159_367_898_576_159;
const TS_A64: f64 = -0.071_584_973_281_401;
const TS_A65: f64 = -0.028_269_050_394_068_38;
const TS_B: [f64; 7] = [
    0.096_460_766_818_065_23,
    0.01,
    0.479_889_650_414_499_6,
    1.379_008_574_103_742,
    -3.290_069_515_436_081,
    2.324_710_524_099_774,
    0.0,
];

/// q of k·θ(θ + p)(θ² + r θ + s): k(p s θ + (s + p r) θ² + (p + r) θ³ + θ⁴).
const fn ts_q1(k: f64, p: f64, r: f64, s: f64) -> [f64; 4] {
    [k * p * s, k * (s + p * r), k * (p + r), k]
}
/// q of k·θ²(θ² + r θ + s).
const fn ts_q2(k: f64, r: f64, s: f64) -> [f64; 4] {
    [0.0, k * s, k * r, k]
}
/// q of k·θ²(θ + u)(θ + w).
const fn ts_q3(k: f64, u: f64, w: f64) -> [f64; 4] {
    [0.0, k * u * w, k * (u + w), k]
}

// The published digits, kept as printed (some exceed f64 precision).
#[allow(clippy::excessive_precision)]
const TSIT5: Tableau = Tableau {
    c: TS_C,
    a: [
        [0.0; 7],
        [TS_C[1], 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [TS_C[2] - TS_A32, TS_A32, 0.0, 0.0, 0.0, 0.0, 0.0],
        [
            TS_C[3] - TS_A42 - TS_A43,
            TS_A42,
            TS_A43,
            0.0,
            0.0,
            0.0,
            0.0,
        ],
        [
            TS_C[4] - TS_A52 - TS_A53 - TS_A54,
            TS_A52,
            TS_A53,
            TS_A54,
            0.0,
            0.0,
            0.0,
        ],
        [
            TS_C[5] - TS_A62 - TS_A63 - TS_A64 - TS_A65,
            TS_A62,
            TS_A63,
            TS_A64,
            TS_A65,
            0.0,
            0.0,
        ],
        TS_B,
    ],
    e: [
        0.001_780_011_052_226,
        0.000_816_434_459_657,
        -0.007_880_878_010_262,
        0.144_711_007_173_263,
        -0.582_357_165_452_555,
        0.458_082_105_929_187,
        -1.0 / 66.0,
    ],
    q: [
        ts_q1(
            -1.053_088_497_729_021_6,
            -1.329_989_018_975_141_2,
            -1.436_402_854_171_635_1,
            0.713_981_691_707_420_9,
        ),
        ts_q2(0.1017, -2.196_656_833_824_975_4, 1.294_985_250_737_463_1),
        ts_q2(
            2.490_627_285_651_252_8,
            -2.385_356_454_720_616_6,
            1.578_034_682_080_924_9,
        ),
        ts_q3(
            -16.548_102_889_244_903,
            -1.217_129_272_955_332_4,
            -0.616_204_060_378_000_9,
        ),
        ts_q3(
            47.379_521_962_819_28,
            -1.203_071_208_372_362_6,
            -0.658_047_292_653_547_4,
        ),
        ts_q3(-34.870_657_861_496_61, -1.2, -2.0 / 3.0),
        ts_q3(2.5, -1.0, -0.6),
    ],
};
