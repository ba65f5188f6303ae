//! granshear-compare: the verdicts users act on. It owns the statistics of correlated series
//! ([`stats`]), the cross-code comparator (`granshear compare`, [`compare_runs`]) and the
//! critical-point analysis (`granshear critical`, [`critical_point`]). It reads only the series
//! format (`granshear_series`), never the engine, so any producer can be judged.

pub mod stats;
