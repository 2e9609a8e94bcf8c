"""hvtfc.report"""
