//! Butcher tableau of Dormand & Prince, "A family of embedded Runge-Kutta formulae",
//! J. Comp. Appl. Math. 6 (1980) 19–26, with the dense-output coefficients of Hairer, Nørsett
//! & Wanner, "Solving Ordinary Differential Equations I", 2nd ed., Springer 1993, II.6
//! (as in their code DOPRI5).

/// Nodes c_i.
pub const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];

/// Stage 2 coefficient.
pub const A21: f64 = 1.0 / 5.0;
/// Stage 3 coefficients.
pub const A3: [f64; 2] = [3.0 / 40.0, 9.0 / 40.0];
/// Stage 4 coefficients.
pub const A4: [f64; 3] = [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0];
/// Stage 5 coefficients.
pub const A5: [f64; 4] = [19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0];
/// Stage 6 coefficients.
pub const A6: [f64; 5] = [
    9017.0 / 3168.0,
    -355.0 / 33.0,
    46732.0 / 5247.0,
    49.0 / 176.0,
    -5103.0 / 18656.0,
];
/// Fifth-order weights (= stage 7 coefficients, FSAL); b_2 = 0.
pub const B: [f64; 6] = [
    35.0 / 384.0,
    0.0,
    500.0 / 1113.0,
    125.0 / 192.0,
    -2187.0 / 6784.0,
    11.0 / 84.0,
];
/// Error weights e = b - b_hat (7 stages; e_2 = 0).
pub const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];
/// Dense-output coefficients d_i (d_2 = 0).
pub const D: [f64; 7] = [
    -12715105075.0 / 11282082432.0,
    0.0,
    87487479700.0 / 32700410799.0,
    -10690763975.0 / 1880347072.0,
    701980252875.0 / 199316789632.0,
    -1453857185.0 / 822651844.0,
    69997945.0 / 29380423.0,
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_sum_to_nodes_and_weights_to_one() {
        assert!((A21 - C[1]).abs() < 1e-15);
        assert!((A3.iter().sum::<f64>() - C[2]).abs() < 1e-15);
        assert!((A4.iter().sum::<f64>() - C[3]).abs() < 1e-15);
        assert!((A5.iter().sum::<f64>() - C[4]).abs() < 1e-14);
        assert!((A6.iter().sum::<f64>() - C[5]).abs() < 1e-14);
        assert!((B.iter().sum::<f64>() - 1.0).abs() < 1e-15);
        assert!(E.iter().sum::<f64>().abs() < 1e-15);
        assert!(D.iter().sum::<f64>().abs() < 1e-12);
    }
}
