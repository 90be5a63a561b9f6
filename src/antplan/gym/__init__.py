"""Gymnasium environments over every registered domain (optional extra ``antplan[gym]``)."""
