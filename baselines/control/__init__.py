"""Control laws and their closed-loop simulations: TVLQR (App. B.4), tracking, passivity (Ch. 6)."""
