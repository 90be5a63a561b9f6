"""antplan: anticipatory planning for long-lived robots (Dhakal, Talukder and Stein)."""

__version__ = "0.1.0"
