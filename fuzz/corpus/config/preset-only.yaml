preset: thesis-corridor
