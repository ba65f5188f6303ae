//! granshear-peers (being written).
