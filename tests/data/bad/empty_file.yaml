# a scenario file with nothing but this comment
