"""hvtfc.pipeline"""
