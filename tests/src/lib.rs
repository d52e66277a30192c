//! fleetlab-tests
