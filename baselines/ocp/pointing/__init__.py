"""The Minimum-Effort Multi-Target Pointing OCP (thesis Sec. 3.3, (3.14)-(3.28))."""
