# expect: 3:25: logging.level: duplicate key (first set at line 3, column 11)
version: 1
logging: {level: debug, level: info}
