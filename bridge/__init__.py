"""Moving data: link transports, the station runtime, guidance and MAVLink output."""
