//! The robots lost during the run, and when the swarm dropped each.

use super::Failure;

/// The robots lost so far.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct Failures(Vec<Failure>);

impl Failures {
    /// Robot `id`'s token went at run time `t`.
    pub fn lost(&mut self, id: u32, t: f64) {
        self.0.push(Failure {
            id,
            killed_at: t,
            detected_at: None,
        });
    }

    /// Robot `id` is back at run time `t` before every survivor dropped it:
    /// its failure is over (the survivors now list a robot that is there).
    pub fn rejoined(&mut self, id: u32, t: f64) {
        for f in self
            .0
            .iter_mut()
            .filter(|f| f.id == id && f.detected_at.is_none())
        {
            f.detected_at = Some(t);
        }
    }

    /// A lost robot is dropped, at run time `t`, once no survivor lists it
    /// among its Delaunay neighbours any more (`listed`).
    pub fn detect(&mut self, t: f64, listed: impl Fn(u32) -> bool) {
        for f in self.0.iter_mut().filter(|f| f.detected_at.is_none()) {
            if !listed(f.id) {
                f.detected_at = Some(t);
            }
        }
    }

    /// Whether a lost robot is still listed by a survivor.
    pub fn pending(&self) -> bool {
        self.0.iter().any(|f| f.detected_at.is_none())
    }

    /// Every failure, in the order they came.
    pub fn all(&self) -> &[Failure] {
        &self.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failure_is_over_once_nobody_lists_the_robot_or_it_is_back() {
        let mut f = Failures::default();
        f.lost(3, 1.0);
        f.lost(4, 1.0);
        assert!(f.pending());
        f.detect(1.1, |id| id == 3);
        assert_eq!(f.all()[1].detected_at, Some(1.1));
        assert!(f.pending());
        f.rejoined(3, 1.2);
        assert_eq!(f.all()[0].detected_at, Some(1.2));
        assert!(!f.pending());
    }
}
