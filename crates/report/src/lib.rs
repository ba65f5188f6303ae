//! granshear-report (being written).
