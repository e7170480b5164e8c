//! Physics validation of evdyn-core against docs/model.md targets, analytic results and symmetries.
//! One test binary (ripgrep/nalgebra style).

mod calibration;
mod coastdown;
mod convergence;
mod driver;
mod faults;
mod linear;
mod maneuvers;
mod math_mode;
mod mitigation;
mod properties;
mod rk45_metrics;
mod rk45_split;
mod scenarios;
mod steady_verdict;
mod sweep_default_integrator;
mod symmetry;
mod validation;
