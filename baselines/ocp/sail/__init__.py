"""The minimum-time solar-sail rendezvous (thesis Sec. 4.3, (4.34)-(4.41))."""
