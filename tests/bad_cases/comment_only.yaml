# expect: the case file is empty
# a file with only comments
# name: demo_shear
# (everything commented out)
