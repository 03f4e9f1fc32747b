//! The paper's estimators and switching strategies (in progress).
