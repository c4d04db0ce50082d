"""The low-thrust orbit problems: orbit raise (Sec. 4.2) and LEO constellation phasing (Ch. 5)."""
