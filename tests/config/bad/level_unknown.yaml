# expect: 4:10: logging.level: 'verbose' is not one of trace, debug, info, warn, error, critical, off
version: 1
logging:
  level: verbose
