"""The virtual test rigs: scenarios, the onboard stack in the loop, trials and their outcome."""
