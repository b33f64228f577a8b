//! Gains and choices of a Cartesian DMP, with documented defaults.

use serde::{Deserialize, Serialize};

use super::DmpError;

/// How the basis-function weights are fitted to the target forcing term.
#[non_exhaustive]
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Regression {
    /// Ridge-regularised global least squares over all basis functions at once:
    /// w = (ΦᵀΦ + λ I)⁻¹ Φᵀ f_d, with λ = `relative_lambda` · trace(ΦᵀΦ) / N so that the
    /// regularisation does not depend on the number of samples or on the phase range.
    /// Reproduces demonstrations best, hence the default.
    Ridge {
        /// Regularisation relative to the mean diagonal of ΦᵀΦ; dimensionless,
        /// typical 1e-10 … 1e-4 (larger for noisy demonstrations), default 1e-8.
        relative_lambda: f64,
    },
    /// Locally weighted regression, one independent weighted fit per basis function:
    /// w_i = Σ_k Ψ_i(x_k) x_k f_d,k / Σ_k Ψ_i(x_k) x_k² (Ijspeert et al. 2013, Eq. 2.14).
    /// Cheaper and local, but the normalised mixture does not reproduce as well.
    Lwr,
}

impl Default for Regression {
    fn default() -> Self {
        Regression::Ridge {
            relative_lambda: 1e-8,
        }
    }
}

/// How the transformation systems are integrated over one step.
#[non_exhaustive]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Integrator {
    /// Explicit Euler with the exponential map for the quaternion (Ude et al. 2014, Eq. 20).
    /// First order in the step: a 1 ms roll-out of a 1 s movement leaves errors of a few mm.
    Euler,
    /// Heun's predictor–corrector (explicit trapezoidal rule); the quaternion is advanced by
    /// the exponential of the mean angular velocity of the step, which keeps it unit and is
    /// second order. Costs two attractor evaluations but one forcing-term evaluation per step
    /// (the end-of-step forcing term is cached in the state). Default.
    #[default]
    Heun,
}

/// Fewest Gaussian basis functions per dimension (`DmpConfig::n_basis`).
pub const MIN_BASIS: usize = 2;

/// Most Gaussian basis functions per dimension (`DmpConfig::n_basis`): the fit solves a
/// system of this size.
pub const MAX_BASIS: usize = 100_000;

/// Configuration of a Cartesian DMP (position + unit-quaternion orientation).
///
/// The defaults are those of Ude et al. (2014): α_z = 48, β_z = α_z / 4 (critical damping),
/// α_x = 2, with 50 basis functions per dimension.
///
/// # References
/// - A. Ude, B. Nemec, T. Petrič, J. Morimoto (2014). Orientation in Cartesian space dynamic
///   movement primitives. IEEE ICRA, pp. 2997–3004. doi:10.1109/ICRA.2014.6907291
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct DmpConfig {
    /// Number of Gaussian basis functions per dimension (the same set drives all six);
    /// at least 2, typical 20–100, default 50.
    pub n_basis: usize,
    /// Damping gain α_z of the transformation systems; dimensionless (per unit of τ),
    /// default 48.
    pub alpha_z: f64,
    /// Stiffness gain β_z; dimensionless, default α_z / 4 = 12 (critical damping).
    pub beta_z: f64,
    /// Decay rate α_x of the canonical phase, τẋ = −α_x x; dimensionless, default 2, so the
    /// phase has fallen to e⁻² ≈ 0.135 at the end of the demonstration.
    pub alpha_x: f64,
    /// Width factor k of the Gaussians, h_i = k / (c_{i+1} − c_i)²: a basis function has fallen
    /// to e^{−k} at its neighbour's centre. Dimensionless, typical 0.5–2, default 1.
    pub width_scale: f64,
    /// Regression used by the fit; default ridge least squares.
    pub regression: Regression,
    /// Integration scheme of the roll-out; default Heun.
    pub integrator: Integrator,
}

impl Default for DmpConfig {
    fn default() -> Self {
        Self {
            n_basis: 50,
            alpha_z: 48.0,
            beta_z: 12.0,
            alpha_x: 2.0,
            width_scale: 1.0,
            regression: Regression::default(),
            integrator: Integrator::default(),
        }
    }
}

impl DmpConfig {
    /// The default configuration with `n_basis` basis functions per dimension.
    pub fn with_basis(n_basis: usize) -> Self {
        Self {
            n_basis,
            ..Self::default()
        }
    }

    /// Checks every field against its valid range (`n_basis` in [`MIN_BASIS`] ..=
    /// [`MAX_BASIS`]).
    pub fn validate(&self) -> Result<(), DmpError> {
        fn positive(field: &'static str, value: f64) -> Result<(), DmpError> {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(DmpError::InvalidParameter {
                    field,
                    value,
                    valid: "a finite number > 0",
                })
            }
        }
        if !(MIN_BASIS..=MAX_BASIS).contains(&self.n_basis) {
            return Err(DmpError::InvalidParameter {
                field: "n_basis",
                value: self.n_basis as f64,
                valid: "an integer in 2..=100000",
            });
        }
        positive("alpha_z", self.alpha_z)?;
        positive("beta_z", self.beta_z)?;
        positive("alpha_x", self.alpha_x)?;
        positive("width_scale", self.width_scale)?;
        if let Regression::Ridge { relative_lambda } = self.regression {
            if !(relative_lambda.is_finite() && relative_lambda >= 0.0) {
                return Err(DmpError::InvalidParameter {
                    field: "regression.relative_lambda",
                    value: relative_lambda,
                    valid: "a finite number >= 0",
                });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_papers() {
        let c = DmpConfig::default();
        assert_eq!(c.n_basis, 50);
        assert_eq!(c.alpha_z, 48.0);
        assert_eq!(c.beta_z, c.alpha_z / 4.0);
        assert_eq!(c.alpha_x, 2.0);
        assert!(c.validate().is_ok());
    }

    #[test]
    fn validation_names_the_field() {
        let c = DmpConfig {
            alpha_x: -1.0,
            ..DmpConfig::default()
        };
        match c.validate() {
            Err(DmpError::InvalidParameter { field, value, .. }) => {
                assert_eq!(field, "alpha_x");
                assert_eq!(value, -1.0);
            }
            other => panic!("unexpected {other:?}"),
        }
        assert!(DmpConfig::with_basis(1).validate().is_err());
    }
}
