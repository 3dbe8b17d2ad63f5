"""Print the default parameter file generated from the schema."""

from rover_kinoplan.config import params_yaml

print(params_yaml(), end='')
