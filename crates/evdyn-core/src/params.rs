//! Vehicle parameters of docs/model.md §9 (Mitsubishi i-MiEV class), with validation.
//!
//! Every field is SI; the name carries the unit. Defaults are the docs/model.md values; the
//! "calibrated" ones (l_F, cornering stiffnesses) hit the source paper's steady cornering.

use crate::error::ParamError;
use crate::math::TAU;

/// Chassis, wheel, drive-train and speed-controller parameters (the tire has its own struct).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct VehicleParams {
    /// Vehicle mass m \[kg\] (default: 1450). Must be > 0.
    pub mass_kg: f64,
    /// Wheelbase l \[m\] (default: 2.55). Must be > 0.
    pub wheelbase_m: f64,
    /// CG to front axle l_F \[m\] (default: 1.370). Must satisfy 0 < l_F < l.
    pub cg_to_front_m: f64,
    /// Front track s_F \[m\] (default: 1.29). Must be > 0.
    pub track_front_m: f64,
    /// Rear track s_R \[m\] (default: 1.29). Must be > 0.
    pub track_rear_m: f64,
    /// CG height h \[m\] (default: 0.55). Must be >= 0.
    pub cg_height_m: f64,
    /// Yaw inertia J_z [kg m^2] (default: 2100). Must be > 0.
    pub yaw_inertia_kg_m2: f64,
    /// Front share of roll stiffness c_roll [-] (default: 0.62). Range 0..=1.
    pub roll_share_front: f64,
    /// Total roll spring constant c_kappa [N/m] (default: 95000; roll output only). Must be > 0.
    pub roll_stiffness_n_m: f64,
    /// Total pitch spring constant c_phi [N/m] (default: 87500; pitch output only). Must be > 0.
    pub pitch_stiffness_n_m: f64,
    /// Lag of the load-transfer accelerations tau_lt \[s\] (default: 0.05). Must be > 0.
    pub load_transfer_lag_s: f64,
    /// Air density rho [kg/m^3] (default: 1.2). Must be >= 0.
    pub air_density_kg_m3: f64,
    /// Drag coefficient c_d [-] (default: 0.35). Must be >= 0.
    pub drag_coefficient: f64,
    /// Frontal area A_f [m^2] (default: 2.0). Must be >= 0.
    pub frontal_area_m2: f64,
    /// Height of the drag force h_W \[m\] (default: 0.6). Must be >= 0.
    pub drag_height_m: f64,
    /// Tire rolling radius r_w \[m\] (default: 0.3). Must be > 0.
    pub wheel_radius_m: f64,
    /// Spin inertia per wheel, incl. reflected rotor, J_w [kg m^2] (default: 1.0). Must be > 0.
    pub wheel_inertia_kg_m2: f64,
    /// Rolling resistance coefficient f_r [-] (default: 0.010). Must be >= 0.
    pub rolling_resistance: f64,
    /// Smoothing speed of sign(omega) omega_s [rad/s] (default: 1.0). Must be > 0.
    pub sign_smoothing_rad_s: f64,
    /// Reduction gear ratio i_g [-] (default: 7). Must be > 0.
    pub gear_ratio: f64,
    /// Gear efficiency eta_g [-] (default: 1.0, both power flows). Must be > 0.
    pub gear_efficiency: f64,
    /// Motor peak torque T_peak [N m] (default: 45). Must be > 0.
    pub motor_peak_torque_nm: f64,
    /// Motor peak power P_max \[W\] (default: 12000). Must be > 0.
    pub motor_peak_power_w: f64,
    /// Maximum motor speed n_max \[rpm\] (default: 8000). Must be > 0.
    pub motor_max_speed_rpm: f64,
    /// Steering ratio i_s = delta_H / delta [-] (default: 74/3.9). Must be > 0.
    pub steering_ratio: f64,
    /// Speed PI proportional gain K_p [N m/(m/s)] per motor (default: 65). Must be >= 0.
    pub speed_kp_nm_s_m: f64,
    /// Speed PI integral gain K_i [N m/m] (default: 140). Must be >= 0.
    pub speed_ki_nm_m: f64,
    /// Anti-windup limit z_max of the PI integral [N m] (default: 45). Must be >= 0.
    pub speed_integral_limit_nm: f64,
    /// Body width b \[m\] (default: 1.475; ISO 3888 gate widths and the body corners of the
    /// gate check, docs/model.md §15.0). Must be > 0.
    pub body_width_m: f64,
    /// Front overhang o_F, front axle to bumper \[m\] (default: 0.4225). Must be >= 0.
    pub front_overhang_m: f64,
    /// Rear overhang o_R, rear axle to bumper \[m\] (default: 0.4225). Must be >= 0.
    pub rear_overhang_m: f64,
}

impl Default for VehicleParams {
    fn default() -> Self {
        VehicleParams {
            mass_kg: 1450.0,
            wheelbase_m: 2.55,
            cg_to_front_m: 1.370,
            track_front_m: 1.29,
            track_rear_m: 1.29,
            cg_height_m: 0.55,
            yaw_inertia_kg_m2: 2100.0,
            roll_share_front: 0.62,
            roll_stiffness_n_m: 95000.0,
            pitch_stiffness_n_m: 87500.0,
            load_transfer_lag_s: 0.05,
            air_density_kg_m3: 1.2,
            drag_coefficient: 0.35,
            frontal_area_m2: 2.0,
            drag_height_m: 0.6,
            wheel_radius_m: 0.3,
            wheel_inertia_kg_m2: 1.0,
            rolling_resistance: 0.010,
            sign_smoothing_rad_s: 1.0,
            gear_ratio: 7.0,
            gear_efficiency: 1.0,
            motor_peak_torque_nm: 45.0,
            motor_peak_power_w: 12000.0,
            motor_max_speed_rpm: 8000.0,
            steering_ratio: 74.0 / 3.9,
            speed_kp_nm_s_m: 65.0,
            speed_ki_nm_m: 140.0,
            speed_integral_limit_nm: 45.0,
            body_width_m: 1.475,
            front_overhang_m: 0.4225,
            rear_overhang_m: 0.4225,
        }
    }
}

/// Gravity g [m/s^2], exactly as docs/model.md §2 fixes it.
pub const GRAVITY_M_S2: f64 = 9.81;

/// Checks `value` is finite and satisfies `ok`, else names `field` and `rule`.
pub(crate) fn check(field: &'static str, value: f64, ok: bool, rule: &'static str) -> Result<(), ParamError> {
    if !value.is_finite() {
        return Err(ParamError::NotFinite { field, value });
    }
    if !ok {
        return Err(ParamError::OutOfRange { field, value, rule });
    }
    Ok(())
}

/// `value > 0` and finite.
pub(crate) fn positive(field: &'static str, value: f64) -> Result<(), ParamError> {
    check(field, value, value > 0.0, "must be > 0")
}

/// `value >= 0` and finite.
pub(crate) fn non_negative(field: &'static str, value: f64) -> Result<(), ParamError> {
    check(field, value, value >= 0.0, "must be >= 0")
}

impl VehicleParams {
    /// Checks every field against the ranges of docs/model.md §9.
    ///
    /// # Errors
    /// The first invalid field, by name, with its value and the rule it breaks.
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("mass_kg", self.mass_kg)?;
        positive("wheelbase_m", self.wheelbase_m)?;
        positive("cg_to_front_m", self.cg_to_front_m)?;
        check(
            "cg_to_front_m",
            self.cg_to_front_m,
            self.cg_to_front_m < self.wheelbase_m,
            "must be < wheelbase_m (l_R = l - l_F must be > 0)",
        )?;
        positive("track_front_m", self.track_front_m)?;
        positive("track_rear_m", self.track_rear_m)?;
        non_negative("cg_height_m", self.cg_height_m)?;
        positive("yaw_inertia_kg_m2", self.yaw_inertia_kg_m2)?;
        check(
            "roll_share_front",
            self.roll_share_front,
            (0.0..=1.0).contains(&self.roll_share_front),
            "must be in 0..=1",
        )?;
        positive("roll_stiffness_n_m", self.roll_stiffness_n_m)?;
        positive("pitch_stiffness_n_m", self.pitch_stiffness_n_m)?;
        positive("load_transfer_lag_s", self.load_transfer_lag_s)?;
        non_negative("air_density_kg_m3", self.air_density_kg_m3)?;
        non_negative("drag_coefficient", self.drag_coefficient)?;
        non_negative("frontal_area_m2", self.frontal_area_m2)?;
        non_negative("drag_height_m", self.drag_height_m)?;
        positive("wheel_radius_m", self.wheel_radius_m)?;
        positive("wheel_inertia_kg_m2", self.wheel_inertia_kg_m2)?;
        non_negative("rolling_resistance", self.rolling_resistance)?;
        positive("sign_smoothing_rad_s", self.sign_smoothing_rad_s)?;
        positive("gear_ratio", self.gear_ratio)?;
        positive("gear_efficiency", self.gear_efficiency)?;
        positive("motor_peak_torque_nm", self.motor_peak_torque_nm)?;
        positive("motor_peak_power_w", self.motor_peak_power_w)?;
        positive("motor_max_speed_rpm", self.motor_max_speed_rpm)?;
        positive("steering_ratio", self.steering_ratio)?;
        non_negative("speed_kp_nm_s_m", self.speed_kp_nm_s_m)?;
        non_negative("speed_ki_nm_m", self.speed_ki_nm_m)?;
        non_negative("speed_integral_limit_nm", self.speed_integral_limit_nm)?;
        positive("body_width_m", self.body_width_m)?;
        non_negative("front_overhang_m", self.front_overhang_m)?;
        non_negative("rear_overhang_m", self.rear_overhang_m)?;
        Ok(())
    }

    /// Distance CG to rear axle l_R = l - l_F \[m\].
    pub fn cg_to_rear_m(&self) -> f64 {
        self.wheelbase_m - self.cg_to_front_m
    }

    /// Static load of one front wheel F_z0,F = m g l_R / (2 l) \[N\] (docs/model.md §5.1).
    pub fn static_load_front_n(&self) -> f64 {
        self.mass_kg * GRAVITY_M_S2 * self.cg_to_rear_m() / (2.0 * self.wheelbase_m)
    }

    /// Static load of one rear wheel F_z0,R = m g l_F / (2 l) \[N\] (docs/model.md §5.1).
    pub fn static_load_rear_n(&self) -> f64 {
        self.mass_kg * GRAVITY_M_S2 * self.cg_to_front_m / (2.0 * self.wheelbase_m)
    }

    /// The body corners (x, y) \[m\] in the body frame: front left, front right, rear left,
    /// rear right (docs/model.md §15.0).
    pub fn body_corners_m(&self) -> [[f64; 2]; 4] {
        let xf = self.cg_to_front_m + self.front_overhang_m;
        let xr = -self.cg_to_rear_m() - self.rear_overhang_m;
        let y = 0.5 * self.body_width_m;
        [[xf, y], [xf, -y], [xr, y], [xr, -y]]
    }

    /// Maximum motor speed n_max [rad/s].
    pub fn motor_max_speed_rad_s(&self) -> f64 {
        self.motor_max_speed_rpm * TAU / 60.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_derived_values_match_model_md() {
        let p = VehicleParams::default();
        p.validate().unwrap();
        assert!((p.static_load_front_n() - 3291.1588).abs() < 1e-4);
        assert!((p.static_load_rear_n() - 3821.0912).abs() < 1e-4);
        assert!((p.steering_ratio - 18.974359).abs() < 1e-6);
        assert!((p.motor_max_speed_rad_s() - 837.758).abs() < 1e-3);
    }

    #[test]
    fn invalid_values_name_the_field() {
        let p = VehicleParams {
            mass_kg: -1.0,
            ..Default::default()
        };
        assert!(matches!(
            p.validate(),
            Err(ParamError::OutOfRange { field: "mass_kg", .. })
        ));
        let p = VehicleParams {
            wheelbase_m: 0.0,
            ..Default::default()
        };
        assert!(matches!(
            p.validate(),
            Err(ParamError::OutOfRange {
                field: "wheelbase_m",
                ..
            })
        ));
        let p = VehicleParams {
            yaw_inertia_kg_m2: f64::NAN,
            ..Default::default()
        };
        assert!(matches!(
            p.validate(),
            Err(ParamError::NotFinite {
                field: "yaw_inertia_kg_m2",
                ..
            })
        ));
        let p = VehicleParams {
            roll_share_front: 1.5,
            ..Default::default()
        };
        assert!(matches!(
            p.validate(),
            Err(ParamError::OutOfRange {
                field: "roll_share_front",
                ..
            })
        ));
    }
}
