"""panodic.report"""
