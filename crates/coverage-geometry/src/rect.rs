use crate::Vec2;

/// An axis-aligned rectangular domain `[x_min, x_max] × [y_min, y_max]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rect {
    /// Lower-left corner.
    pub min: Vec2,
    /// Upper-right corner.
    pub max: Vec2,
}

/// Why a rectangle is not a valid domain.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RectError {
    /// A bound is NaN or infinite.
    #[error("domain bounds must be finite, got x = [{0}, {1}], y = [{2}, {3}]")]
    NotFinite(f64, f64, f64, f64),
    /// A side has zero or negative length.
    #[error("domain must have positive width and height, got x = [{0}, {1}], y = [{2}, {3}]")]
    Empty(f64, f64, f64, f64),
}

impl Rect {
    /// A validated rectangle from its x and y ranges.
    ///
    /// # Errors
    /// [`RectError`] if a bound is not finite or a side is not positive.
    pub fn new(x: [f64; 2], y: [f64; 2]) -> Result<Self, RectError> {
        let all = [x[0], x[1], y[0], y[1]];
        if all.iter().any(|v| !v.is_finite()) {
            return Err(RectError::NotFinite(x[0], x[1], y[0], y[1]));
        }
        if x[1] <= x[0] || y[1] <= y[0] {
            return Err(RectError::Empty(x[0], x[1], y[0], y[1]));
        }
        Ok(Self {
            min: Vec2::new(x[0], y[0]),
            max: Vec2::new(x[1], y[1]),
        })
    }

    /// Width times height.
    pub fn area(&self) -> f64 {
        (self.max.x - self.min.x) * (self.max.y - self.min.y)
    }

    /// Length of the diagonal: the scale of every relative tolerance.
    pub fn diagonal(&self) -> f64 {
        (self.max - self.min).norm()
    }

    /// Whether `p` lies in the closed rectangle, up to `slack` (absolute).
    pub fn contains(&self, p: Vec2, slack: f64) -> bool {
        p.x >= self.min.x - slack
            && p.x <= self.max.x + slack
            && p.y >= self.min.y - slack
            && p.y <= self.max.y + slack
    }

    /// The closest point of the rectangle to `p` (identity inside).
    pub fn project(&self, p: Vec2) -> Vec2 {
        Vec2::new(
            p.x.clamp(self.min.x, self.max.x),
            p.y.clamp(self.min.y, self.max.y),
        )
    }

    /// The four corners, counter-clockwise from the lower-left one.
    pub fn corners(&self) -> [Vec2; 4] {
        [
            self.min,
            Vec2::new(self.max.x, self.min.y),
            self.max,
            Vec2::new(self.min.x, self.max.y),
        ]
    }

    /// The centre of the rectangle.
    pub fn center(&self) -> Vec2 {
        (self.min + self.max) * 0.5
    }
}
