"""The validation report: the paper's table reproduced, compared, written out."""
