# expect: 5:17: synthetic.steam.blob_count: expected an integer, got '0x10'
version: 1
synthetic:
  steam:
    blob_count: 0x10
