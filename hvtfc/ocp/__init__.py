"""hvtfc.ocp"""
