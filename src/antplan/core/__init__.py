"""The core: types, errors, atomic io and the Domain protocol, below every stage."""
