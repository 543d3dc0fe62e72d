/// How finely the cell integrals are resolved.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuadratureSettings {
    /// Gauss–Legendre nodes per edge segment (exact for polynomials of degree
    /// `2n - 1` along the segment).
    pub nodes_per_segment: usize,
    /// Segments are no longer than this times `sqrt(min bump width)`.
    pub segment_per_sqrt_width: f64,
    /// An edge is cut into at most this many segments.
    pub max_segments_per_edge: usize,
}

impl Default for QuadratureSettings {
    fn default() -> Self {
        Self {
            nodes_per_segment: 8,
            segment_per_sqrt_width: 1.0,
            max_segments_per_edge: 256,
        }
    }
}

/// Why quadrature settings are invalid.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum QuadratureError {
    /// A field is out of range.
    #[error("quadrature.{field}: expected {expected}")]
    Field {
        /// The field.
        field: &'static str,
        /// What was expected.
        expected: &'static str,
    },
}

impl QuadratureSettings {
    /// Checks the fields.
    ///
    /// # Errors
    /// [`QuadratureError`] naming the first invalid field.
    pub fn validate(&self) -> Result<(), QuadratureError> {
        if !(1..=64).contains(&self.nodes_per_segment) {
            return Err(QuadratureError::Field {
                field: "nodes_per_segment",
                expected: "an integer in 1..=64",
            });
        }
        if !(self.segment_per_sqrt_width.is_finite() && self.segment_per_sqrt_width > 0.0) {
            return Err(QuadratureError::Field {
                field: "segment_per_sqrt_width",
                expected: "a positive finite number",
            });
        }
        if self.max_segments_per_edge == 0 {
            return Err(QuadratureError::Field {
                field: "max_segments_per_edge",
                expected: "a positive integer",
            });
        }
        Ok(())
    }
}
