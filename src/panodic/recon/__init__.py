"""panodic.recon"""
