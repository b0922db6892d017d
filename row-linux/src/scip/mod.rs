//! Hokuyo SCIP 2.0: codec, TCP client and virtual sensor.
