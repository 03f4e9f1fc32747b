//! Cavity-QED physics core (in progress).
