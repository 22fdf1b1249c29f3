//! [`Params::validate`]: every group's ranges and rules (declared by the group's owner), then
//! the rules that span groups, checked once after every source is applied (a `-p` may complete
//! what a file started). The first broken rule is returned, naming the parameter, its value and
//! the rule. STYLE "Errors and configuration": the typed struct makes nav2_amcl's
//! string-compare tautology impossible.

use super::Params;
use super::error::ParamsError;
use fpl_core::params::ParamError;

impl From<ParamError> for ParamsError {
    fn from(e: ParamError) -> Self {
        Self::Invalid {
            name: e.field,
            value: e.value,
            reason: e.reason,
        }
    }
}

impl Params {
    /// Checks every range and rule.
    pub fn validate(&self) -> Result<(), ParamsError> {
        self.validate_groups()?;
        self.validate_across_groups()?;
        Ok(())
    }

    /// The rules that relate parameters of different groups.
    fn validate_across_groups(&self) -> Result<(), ParamError> {
        if self.alignment.known_scale {
            ParamError::check(
                self.floorplan.resolution > 0.0,
                "alignment.known_scale",
                true,
                "a known scale needs floorplan.resolution > 0",
            )?;
            ParamError::check(
                self.reconstruction.backend.is_metric(),
                "alignment.known_scale",
                true,
                format!(
                    "a known scale needs a metric reconstruction (depth), not `{}`",
                    self.reconstruction.backend
                ),
            )?;
        }
        Ok(())
    }
}
