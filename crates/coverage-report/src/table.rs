use crate::LawReport;

/// A one-screen table of the per-law figures.
pub fn summary_table(scenario: &str, laws: &[(&str, LawReport)]) -> String {
    let mut s = format!(
        "scenario {scenario}\n{:<21} {:>11} {:>15} {:>15} {:>10} {:>10} {:>10}\n",
        "law", "∫J dt", "∫‖u‖² asked", "∫‖u‖² applied", "J(0)", "J(T)", "max J"
    );
    for (name, r) in laws {
        let m = &r.metrics;
        s.push_str(&format!(
            "{:<21} {:>11.4} {:>15.4} {:>15.4} {:>10.4} {:>10.3e} {:>10.4}\n",
            name,
            m.integral_j,
            m.integral_effort,
            m.integral_effort_applied,
            m.initial_j,
            m.final_j,
            m.max_j
        ));
    }
    s
}
