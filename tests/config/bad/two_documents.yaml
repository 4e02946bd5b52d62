# expect: 4:1: a second YAML document ('---'); a config is one document
version: 1
---
version: 1
