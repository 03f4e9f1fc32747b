//! FMI 2.0 modelDescription types (in progress).
