"""hvtfc.physics"""
