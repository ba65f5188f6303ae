//! granshear-engine (being written).
