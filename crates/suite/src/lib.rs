//! granshear-suite (being written).
