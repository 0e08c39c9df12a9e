units: mm
points: !!python/object/apply:os.system ["touch nurbs_pwned_marker"]
