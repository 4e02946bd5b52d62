# The daemon's configuration for every replay case: the defaults, no Modbus server (the cases
# compare the CSV only). A case's own config.yaml, where it has one, is used instead.
version: 1
plc:
  listen_address: ""
