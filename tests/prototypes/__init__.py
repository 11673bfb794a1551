"""Prototypes that are not the paper's ARQ, written as a user writes them: a copy of the paper ARQ's
spec with its numbers changed, each with the source and the note the user would give it."""
