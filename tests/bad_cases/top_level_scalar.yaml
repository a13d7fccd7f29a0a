# expect: case file: expected a mapping of keys, got str
# a bare string
demo_shear
