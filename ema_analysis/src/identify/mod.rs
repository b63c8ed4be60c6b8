//! identify (to be written).
