"""The shipped study files (package data ``railmdo.studies``): ``railmdo run NAME`` runs one."""
