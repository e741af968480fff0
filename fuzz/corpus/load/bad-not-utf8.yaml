title: café
machine: {}
