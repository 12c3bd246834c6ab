"""What every layer shares: the names, the typed params, atomic writes, the rolling rates."""
