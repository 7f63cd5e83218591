"""Readers and writers of mechanism descriptions; unit conversion to SI happens here."""
from .imp import (Deck, DeckRun, DeckWarning, ForceStatement, Request, Statement, Tolerance,
                  design_joint_values, parse_deck, read_deck, run_deck, write_deck)

__all__ = ["Deck", "DeckRun", "DeckWarning", "ForceStatement", "Request", "Statement", "Tolerance",
           "design_joint_values", "parse_deck", "read_deck", "run_deck", "write_deck"]
