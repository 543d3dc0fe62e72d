/// A scenario that cannot be used, with where it came from.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{origin}: {message}")]
pub struct ScenarioError {
    /// The file (or other origin) of the scenario.
    pub origin: String,
    /// What is wrong, naming the field and the expected value.
    pub message: String,
}

impl ScenarioError {
    pub(crate) fn new(origin: &str, message: impl Into<String>) -> Self {
        Self {
            origin: origin.to_owned(),
            message: message.into(),
        }
    }
}
