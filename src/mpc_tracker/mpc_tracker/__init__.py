"""mpc_tracker."""
