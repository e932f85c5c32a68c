rmgs_module(rmgs_sensors
  SOURCES types.cpp sensor_config.cpp proto_conversion.cpp stream_order.cpp
  PUBLIC rmgs_core rmgs_proto)
