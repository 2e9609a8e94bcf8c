"""hvtfc.surrogates"""
