"""What every ParetoLane node shares: parameter files and their schemas, QoS and topic names,
the executor, the TrafficState CDR codec, message <-> numpy conversions, message checks."""
