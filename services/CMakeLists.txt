# Services are added here, one folder each.
