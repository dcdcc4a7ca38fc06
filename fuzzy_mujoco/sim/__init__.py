"""The signal chain and the loop that steps it: the only caller of ``mj_step``."""
