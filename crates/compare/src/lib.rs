//! granshear-compare (being written).
